# learner targets

# --- nn: MLPs, optimisers and batched functions (owner: nn) -------------------------------
cimarl_library(cimarl_nn nn/mlp.cc nn/optim.cc nn/functions.cc)
target_link_libraries(cimarl_nn PUBLIC Eigen3::Eigen cimarl_common)
# GCC 12 flags its own AVX-512 intrinsics (_mm512_undefined_ps), inlined through Eigen, as
# maybe-uninitialized (GCC bug 105593, fixed in 13); PUBLIC as every user includes Eigen.
target_compile_options(cimarl_nn PUBLIC
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-maybe-uninitialized>)

# Standalone timing of forward+backward on the actor and critic shapes (not a test).
add_executable(mlp_timing nn/tools/mlp_timing.cc)
target_link_libraries(mlp_timing PRIVATE cimarl_nn cimarl_warnings)
# --- end nn -------------------------------------------------------------------------------

# --- algorithms: policies, curiosity, the MADDPG family, checkpoints ----------------------
cimarl_proto_library(cimarl_checkpoint_proto learner/proto/checkpoint.proto)
# The names and what other roles know of each (no algorithm code: replay links this).
cimarl_library(cimarl_algorithm_info algorithm_info.cc)
target_link_libraries(cimarl_algorithm_info PUBLIC cimarl_common)
cimarl_library(cimarl_learner policy.cc state_io.cc curiosity.cc actor_critic.cc maac.cc checkpoint.cc
               metrics_csv.cc actor_set.cc algorithm_factory.cc)
target_link_libraries(cimarl_learner PUBLIC cimarl_nn cimarl_checkpoint_proto cimarl_replay
                      cimarl_algorithm_info cimarl_common)

# Single-process training and evaluation: rollout + replay + algorithm.
cimarl_library(cimarl_trainer trainer.cc evaluate.cc periodic_eval.cc)
target_link_libraries(cimarl_trainer PUBLIC cimarl_learner cimarl_actor cimarl_sim cimarl_tensorboard)
# --- end algorithms -----------------------------------------------------------------------

# --- distributed roles (owner: system, issue 4) --------------------------------------------
# What every role derives from the config (identity, shapes, schedule) and shares (Status).
cimarl_library(cimarl_service_context service_context.cc)
target_link_libraries(cimarl_service_context PUBLIC cimarl_algorithm_info cimarl_sim cimarl_dds)
# The learner role over DDS.
cimarl_library(cimarl_learner_service learner_service.cc)
# cimarl_trainer: the periodic evaluation (learner/periodic_eval.h) in the learner process.
target_link_libraries(cimarl_learner_service PUBLIC cimarl_service_context cimarl_learner
                      cimarl_trainer cimarl_tensorboard)
# --- end distributed roles ------------------------------------------------------------------

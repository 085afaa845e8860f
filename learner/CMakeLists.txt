# learner targets

# --- algorithms: policies, curiosity, the MADDPG family, checkpoints ----------------------
cimarl_proto_library(cimarl_checkpoint_proto learner/proto/checkpoint.proto)
cimarl_library(cimarl_learner state_io.cc curiosity.cc actor_critic.cc maac.cc checkpoint.cc
               metrics_csv.cc actor_set.cc algorithm_factory.cc)
target_link_libraries(cimarl_learner PUBLIC cimarl_policy cimarl_nn cimarl_checkpoint_proto
                      cimarl_replay cimarl_algorithm_info cimarl_common)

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

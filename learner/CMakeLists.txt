# learner: the algorithms (the MADDPG family, MAAC, curiosity), checkpoints and evaluation.
# What drives them (schedule, files, resume) is in driver/; the DDS roles in distributed/.
cimarl_proto_library(cimarl_checkpoint_proto learner/proto/checkpoint.proto)
cimarl_library(cimarl_learner state_io.cc curiosity.cc actor_critic.cc maac.cc checkpoint.cc
               metrics_csv.cc actor_set.cc algorithm_factory.cc nonfinite_counter.cc)
target_link_libraries(cimarl_learner PUBLIC cimarl_policy cimarl_nn cimarl_checkpoint_proto
                      cimarl_replay cimarl_algorithm_info cimarl_common)

# Evaluation (exploration off), at the end of a run and periodically during training.
cimarl_library(cimarl_evaluation evaluate.cc periodic_eval.cc)
target_link_libraries(cimarl_evaluation PUBLIC cimarl_learner cimarl_actor cimarl_sim)

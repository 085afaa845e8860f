# learner: the algorithms (the MADDPG family, MAAC, curiosity), checkpoints and the
# single-process trainer. The DDS roles that run them are in distributed/.
cimarl_proto_library(cimarl_checkpoint_proto learner/proto/checkpoint.proto)
cimarl_library(cimarl_learner state_io.cc curiosity.cc actor_critic.cc maac.cc checkpoint.cc
               metrics_csv.cc actor_set.cc algorithm_factory.cc nonfinite_counter.cc)
target_link_libraries(cimarl_learner PUBLIC cimarl_policy cimarl_nn cimarl_checkpoint_proto
                      cimarl_replay cimarl_algorithm_info cimarl_common)

# Single-process training and evaluation: rollout + replay + algorithm.
cimarl_library(cimarl_trainer trainer.cc evaluate.cc periodic_eval.cc)
target_link_libraries(cimarl_trainer PUBLIC cimarl_learner cimarl_actor cimarl_sim cimarl_tensorboard)

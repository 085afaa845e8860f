# distributed: the training system over DDS (docs/distributed.md). Above actor/, learner/ and
# replay/, which know nothing of it; below cli/. Checked by tests/deploy/layers_test.sh.

# What every role derives from the config (identity, shapes, schedule) and shares: Status
# publishing, reader waitsets, the policy-lag summary.
cimarl_library(cimarl_service_context service_context.cc)
target_link_libraries(cimarl_service_context PUBLIC cimarl_algorithm_info cimarl_sim cimarl_replay
                      cimarl_dds)

# The three roles.
cimarl_library(cimarl_replay_service replay_service.cc)
target_link_libraries(cimarl_replay_service PUBLIC cimarl_service_context cimarl_replay)
cimarl_library(cimarl_rollout_service rollout_service.cc)
target_link_libraries(cimarl_rollout_service PUBLIC cimarl_service_context cimarl_actor
                      cimarl_tensorboard)
cimarl_library(cimarl_learner_service learner_service.cc)
# cimarl_trainer: the training driver (driver/training_driver.h), as `cimarl train`'s.
target_link_libraries(cimarl_learner_service PUBLIC cimarl_service_context cimarl_learner
                      cimarl_trainer cimarl_tensorboard)

# `cimarl launch`'s run: the roles as supervised child processes (restarts, give-up, the
# watchdog), their statuses on a board written to status.jsonl.
cimarl_library(cimarl_launcher launcher.cc supervisor.cc status_board.cc)
target_link_libraries(cimarl_launcher PUBLIC cimarl_service_context cimarl_replay
                      nlohmann_json::nlohmann_json)

# driver: what drives an algorithm (update schedule, warm-up, periodic evaluation, CSV and
# TensorBoard, checkpoints, resume), for the single-process trainer and the learner role.
# Above learner/ (the algorithms), below distributed/ (checked by deploy/check-layers.sh).
# cimarl_trainer: the driver, the single-process trainer and evaluation (what `cimarl train`,
# `eval` and the learner role link).
cimarl_library(cimarl_trainer training_driver.cc trainer.cc)
target_link_libraries(cimarl_trainer PUBLIC cimarl_evaluation cimarl_learner cimarl_actor
                      cimarl_replay cimarl_sim cimarl_tensorboard)

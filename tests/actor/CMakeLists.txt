cimarl_test(actor_test SOURCES rollout_test.cc rollout_episodes_test.cc LIBS cimarl_actor)
# Its own binary: it interposes malloc for the whole process.
cimarl_test(act_no_alloc_test SOURCES act_no_alloc_test.cc LIBS cimarl_learner)

cimarl_test(actor_test SOURCES rollout_test.cc LIBS cimarl_actor)

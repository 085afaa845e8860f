cimarl_test(replay_test SOURCES replay_buffer_test.cc LIBS cimarl_replay)

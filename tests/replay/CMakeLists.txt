cimarl_test(replay_test SOURCES replay_buffer_test.cc service_snapshot_test.cc request_queue_test.cc
            rate_limiter_test.cc
            LIBS cimarl_replay)

# distributed/ on its own, without DDS traffic: launch's Supervisor (restart policy, give-up,
# watchdog, bounded stops, with shell children) and its status board (status.jsonl's lines).
cimarl_test(distributed_test SOURCES supervisor_test.cc status_board_test.cc
            LIBS cimarl_launcher nlohmann_json::nlohmann_json)

cimarl_test(cli_train_test SOURCES train_eval_cli_test.cc LIBS cimarl_common nlohmann_json::nlohmann_json)

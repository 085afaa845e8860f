cimarl_test(cli_train_test SOURCES train_eval_cli_test.cc train_eval_turtlebot3_cli_test.cc LIBS cimarl_common nlohmann_json::nlohmann_json)
cimarl_test(cli_experiment_test SOURCES experiment_test.cc experiment_stats_test.cc
            experiment_results_test.cc experiment_turtlebot3_test.cc
            LIBS cimarl_experiment cimarl_common nlohmann_json::nlohmann_json)
cimarl_test(cli_tensorboard_test SOURCES tensorboard_cli_test.cc
            LIBS cimarl_tensorboard cimarl_common nlohmann_json::nlohmann_json)
cimarl_test(cli_render_test SOURCES render_test.cc LIBS cimarl_render cimarl_common)
add_dependencies(cli_render_test cimarl)
cimarl_test(cli_report_test SOURCES report_test.cc LIBS cimarl_report cimarl_common)
add_dependencies(cli_report_test cimarl)
# The report page opened in headless Chromium (deploy/install-deps.sh installs it): a
# screenshot and the rendered DOM holding the run's numbers. Fails when chromium is absent.
add_test(NAME cli.report_chromium
         COMMAND bash ${PROJECT_SOURCE_DIR}/bench/report_chromium.sh --cimarl $<TARGET_FILE:cimarl>
                 --keep-dir ${CMAKE_CURRENT_BINARY_DIR}/report_chromium)
set_tests_properties(cli.report_chromium PROPERTIES TIMEOUT 180)
cimarl_test(cli_nonfinite_test SOURCES nonfinite_cli_test.cc LIBS cimarl_learner cimarl_common)
add_dependencies(cli_nonfinite_test cimarl)
cimarl_test(cli_flags_test SOURCES flag_checks_test.cc LIBS cimarl_common)
add_dependencies(cli_flags_test cimarl)
cimarl_test(cli_role_folder_test SOURCES role_folder_cli_test.cc LIBS cimarl_common)
add_dependencies(cli_role_folder_test cimarl)

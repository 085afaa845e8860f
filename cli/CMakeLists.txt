add_executable(cimarl main.cc flag_checks.cc sim_commands.cc bench_commands.cc train_commands.cc dds_commands.cc
               bench_update.cc)
# Distributed roles and the launcher (owner: system, issue 4).
target_sources(cimarl PRIVATE launch.cc secure_option.cc)
target_link_libraries(cimarl PRIVATE cimarl_replay_service cimarl_learner_service cimarl_rollout_service
                      cimarl_launcher)
target_link_libraries(cimarl PRIVATE cimarl_build_info cimarl_trainer cimarl_dds cimarl_common cimarl_sim CLI11::CLI11 nlohmann_json::nlohmann_json
                      cimarl_warnings cimarl_opt)
target_include_directories(cimarl PRIVATE ${PROJECT_SOURCE_DIR})
# `cimarl experiment`: plans of runs, the process pool, results (depends on the command line
# and file formats of train/eval only, not on the learner).
cimarl_proto_library(cimarl_experiment_proto cli/proto/experiment.proto)
cimarl_library(cimarl_experiment experiment/plan.cc experiment/run_files.cc
               experiment/runner.cc experiment/results.cc experiment/stats.cc
               experiment/learning_speed.cc)
target_link_libraries(cimarl_experiment PUBLIC cimarl_experiment_proto cimarl_common
                      PRIVATE nlohmann_json::nlohmann_json)
target_sources(cimarl PRIVATE experiment_commands.cc)
target_link_libraries(cimarl PRIVATE cimarl_experiment)
# `cimarl tb-dump`: TensorBoard event files (common/tensorboard/).
target_sources(cimarl PRIVATE tb_commands.cc)
target_link_libraries(cimarl PRIVATE cimarl_tensorboard)
# `cimarl render`: episodes recorded through VectorEnv::scene and drawn with cairo (the
# only target that links cairo).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
cimarl_library(cimarl_render render/episode_trace.cc render/draw.cc)
target_link_libraries(cimarl_render PUBLIC cimarl_learner cimarl_sim PRIVATE PkgConfig::CAIRO)
target_sources(cimarl PRIVATE render_commands.cc)
target_link_libraries(cimarl PRIVATE cimarl_render)
# `cimarl report`: one HTML page of a run directory (data loading, charts, the page, and an
# evaluation with render's drawings).
cimarl_library(cimarl_report report/run_data.cc report/charts.cc report/svg_chart.cc
               report/html_page.cc report/run_evaluation.cc)
target_link_libraries(cimarl_report PUBLIC cimarl_render cimarl_trainer cimarl_tensorboard
                      cimarl_common PRIVATE nlohmann_json::nlohmann_json)
target_sources(cimarl PRIVATE report_commands.cc)
target_link_libraries(cimarl PRIVATE cimarl_report)
# `cimarl record`, `drive`, `sim-robots`: ROS 2 robots over DDS (ros2/).
target_sources(cimarl PRIVATE ros2_commands.cc)
target_link_libraries(cimarl PRIVATE cimarl_ros2)

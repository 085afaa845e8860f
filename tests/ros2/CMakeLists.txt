# tests/ros2: the ROS 2 layer (ros2/). The layout tests run Node.js with the npm packages of
# tests/ros2/js (deploy/install-deps.sh installs them).
cimarl_test(ros2_wire_test SOURCES wire_test.cc qos_test.cc
            LIBS cimarl_ros2 nlohmann_json::nlohmann_json)
target_include_directories(ros2_wire_test PRIVATE ${PROJECT_SOURCE_DIR})
cimarl_test(ros2_scan_test SOURCES scan_test.cc LIBS cimarl_ros2 cimarl_sim)
cimarl_test(ros2_mcap_test SOURCES mcap_test.cc LIBS cimarl_ros2 nlohmann_json::nlohmann_json)
add_dependencies(ros2_mcap_test cimarl)
# sim-robots and drive as processes over loopback DDS, with a trained checkpoint (600
# episodes, trained once per run of the suite).
cimarl_test(ros2_robots_test SOURCES robots_test.cc LIBS cimarl_ros2 nlohmann_json::nlohmann_json)
add_dependencies(ros2_robots_test cimarl)
target_compile_definitions(ros2_robots_test PRIVATE
                           CIMARL_ROS2_TEST_CACHE="${CMAKE_CURRENT_BINARY_DIR}/cache")

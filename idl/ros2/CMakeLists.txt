# ROS 2 wire types (ros2.idl, as rmw_cyclonedds_cpp puts them on the wire), compiled to C by
# idlc like idl/cimarl.idl. Target: cimarl_ros2_idl; header "idl/ros2/ros2.h".
idlc_generate(TARGET cimarl_ros2_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/ros2.idl
              WARNINGS no-implicit-extensibility)
target_include_directories(cimarl_ros2_idl INTERFACE ${PROJECT_BINARY_DIR})

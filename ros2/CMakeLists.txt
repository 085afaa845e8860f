# cimarl_ros2: ROS 2 robots over Cyclone DDS (docs/ros2.md): the wire types' C++ side, CDR
# bytes, topic names and QoS, scan resampling and the observation, the MCAP writer and reader,
# the policy runner (`cimarl drive`) and the simulated robot server (`cimarl sim-robots`).
cimarl_library(cimarl_ros2 messages.cc cdr.cc topics.cc endpoint.cc scan.cc observation.cc
               policy.cc mcap.cc msg_definitions.cc robot_messages.cc recorder.cc
               robot_topics.cc driver.cc robot_server.cc)
target_link_libraries(cimarl_ros2 PUBLIC cimarl_ros2_idl cimarl_dds CycloneDDS::ddsc cimarl_sim
                      cimarl_learner cimarl_build_info cimarl_common)

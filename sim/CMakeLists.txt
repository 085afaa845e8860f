# Scenario files are globbed so that adding a scenario is one file plus one registry line.
file(GLOB particle_scenarios CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/particle/scenarios/*.cc)

# The TurtleBot3 world on DART; its description (nav_spec) needs no DART.
find_package(DART 6.12 REQUIRED COMPONENTS collision-bullet CONFIG)
# DART is built for baseline x86-64: Eigen objects crossing into it must keep its 16-byte
# alignment (with -march=native's AVX they get 32 and the heap breaks). Source options
# come after the inherited -march=native, so these files are built for x86-64-v2 (no AVX).
# Nothing of Eigen or DART appears in this library's headers.
set(tb3_sources turtlebot3/nav_spec.cc turtlebot3/goals.cc turtlebot3/nav_world.cc
    turtlebot3/nav_env.cc turtlebot3/observation.cc)
add_library(cimarl_sim_tb3 STATIC ${tb3_sources})
set_source_files_properties(${tb3_sources} PROPERTIES COMPILE_OPTIONS "-march=x86-64-v2;-mtune=native")
target_include_directories(cimarl_sim_tb3 PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(cimarl_sim_tb3 PRIVATE $<$<CONFIG:Release>:-O3>)
target_link_libraries(cimarl_sim_tb3 PUBLIC cimarl_common PRIVATE cimarl_warnings dart
                      dart-collision-bullet)
# DART's headers (and Eigen, Bullet through them) are third-party: no warnings from them.
get_target_property(dart_includes dart INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(cimarl_sim_tb3 SYSTEM PRIVATE ${dart_includes})

cimarl_library(cimarl_sim
  make_env.cc
  controllers.cc
  particle/world_state.cc
  particle/physics.cc
  particle/scenario_registry.cc
  particle/particle_env.cc
  particle/reference_replay.cc
  ${particle_scenarios})
target_link_libraries(cimarl_sim PUBLIC cimarl_common cimarl_sim_tb3 PRIVATE nlohmann_json::nlohmann_json)
# sqrt without errno handling becomes one vector instruction; no fused multiply-add, as the
# reference computes: results match it operation for operation.
target_compile_options(cimarl_sim PRIVATE -fno-math-errno -ffp-contract=off)

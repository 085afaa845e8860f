# DDS wire types, compiled to C by idlc (cyclonedds-tools). Target: cimarl_idl (INTERFACE,
# generated sources and header "cimarl.h").
idlc_generate(TARGET cimarl_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/cimarl.idl
              WARNINGS no-implicit-extensibility)
# Included as "idl/cimarl.h".
target_include_directories(cimarl_idl INTERFACE ${PROJECT_BINARY_DIR})
add_subdirectory(ros2)

cimarl_test(dds_test SOURCES dds_config_test.cc endpoint_test.cc validation_test.cc
            loopback_sockets_test.cc LIBS cimarl_dds)
# dds_config_test runs `cimarl dds-config`.
add_dependencies(dds_test cimarl)

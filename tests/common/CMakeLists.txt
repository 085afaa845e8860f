cimarl_test(common_test SOURCES config_test.cc random_test.cc files_test.cc LIBS cimarl_common)

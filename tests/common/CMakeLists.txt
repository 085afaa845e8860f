cimarl_test(common_test SOURCES config_test.cc random_test.cc random_streams_test.cc files_test.cc
            process_test.cc run_folder_test.cc
            LIBS cimarl_common)
cimarl_test(common_tensorboard_test SOURCES tensorboard/tfrecord_test.cc tensorboard/event_file_test.cc
            LIBS cimarl_tensorboard)

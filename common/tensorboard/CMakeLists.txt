# cimarl_tensorboard: TensorBoard event files (TFRecord framing, a writer thread, a reader).
cimarl_library(cimarl_tensorboard tfrecord.cc event_writer.cc event_reader.cc tags.cc)
target_link_libraries(cimarl_tensorboard PUBLIC cimarl_common)

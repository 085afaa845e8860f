# learner tests

# --- nn (owner: nn) -----------------------------------------------------------------------
cimarl_test(nn_test
  SOURCES nn_mlp_test.cc nn_functions_test.cc nn_optim_test.cc nn_no_alloc_test.cc
  LIBS cimarl_nn)
# --- end nn -------------------------------------------------------------------------------

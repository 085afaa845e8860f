# nn tests: MLPs, functions, optimisers, the attention critic, the policy set, no allocation.
cimarl_test(nn_test
  SOURCES mlp_test.cc functions_test.cc optim_test.cc no_alloc_test.cc attention_critic_test.cc
          policy_test.cc
  LIBS cimarl_nn cimarl_policy)

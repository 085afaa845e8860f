# Networks on Eigen, below both actor/ and learner/: MLPs, MAAC's attention critic, optimisers,
# batched functions (cimarl_nn) and the actors' policy set (cimarl_policy), which rollout
# workers act with.
cimarl_library(cimarl_nn mlp.cc optim.cc functions.cc attention_critic.cc)
target_link_libraries(cimarl_nn PUBLIC Eigen3::Eigen cimarl_common)
# GCC 12 flags its own AVX-512 intrinsics (_mm512_undefined_ps), inlined through Eigen, as
# maybe-uninitialized (GCC bug 105593, fixed in 13); PUBLIC as every user includes Eigen.
target_compile_options(cimarl_nn PUBLIC
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-maybe-uninitialized>)

cimarl_library(cimarl_policy policy.cc)
target_link_libraries(cimarl_policy PUBLIC cimarl_nn cimarl_algorithm_info)

# Standalone timing of forward+backward on the actor and critic shapes (not a test).
add_executable(mlp_timing tools/mlp_timing.cc)
target_link_libraries(mlp_timing PRIVATE cimarl_nn cimarl_warnings)

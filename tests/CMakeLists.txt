# Tests mirror the source tree: tests/<area>/ tests <area>/.
# cimarl_test(name SOURCES ... LIBS ...) builds one gtest binary and registers its cases.
function(cimarl_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock cimarl_warnings)
  target_compile_definitions(${name} PRIVATE
    CIMARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CIMARL_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    CIMARL_BINARY="$<TARGET_FILE:cimarl>")
  # CYCLONEDDS_URI cleared: no test leaves loopback because of the environment it runs in
  # (tests/support/test_domains.h clears it too, for runs outside ctest).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 ENVIRONMENT "CYCLONEDDS_URI=")
endfunction()

foreach(area common nn sim learner replay actor driver dds distributed cli system ros2)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()

# Lint in the test suite: every tracked source is clang-formatted (deploy/lint.sh).
add_test(NAME lint.clang_format COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/lint.sh)
# The layers go one way (deploy/check-layers.sh), and the check finds one that does not.
add_test(NAME lint.layers
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/layers_test.sh ${PROJECT_SOURCE_DIR})

# Every relative Markdown link resolves (deploy/check-links.sh), and the check finds one that
# does not.
add_test(NAME lint.links
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/links_test.sh ${PROJECT_SOURCE_DIR})

# deploy/make-security.sh refuses planted links and folders others own or can write.
add_test(NAME deploy.make_security
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/make_security_test.sh ${PROJECT_SOURCE_DIR})

# The README's main job (deploy/run.sh) on a reduced episode count, over loopback DDS.
add_test(NAME deploy.main_job
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/main_job_test.sh $<TARGET_FILE:cimarl>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(deploy.main_job PROPERTIES TIMEOUT 300
                     ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")

# Every fuzz target a few seconds from its seed corpus (bench/fuzz.sh; the fuzz build, made
# by deploy/build.sh, or here if missing or out of date). No DDS participant is created:
# messages are decoded in memory. Skipped (77) only without clang-14/libFuzzer.
set(CIMARL_FUZZ_BUILD_DIR ${PROJECT_BINARY_DIR}/fuzz-build CACHE PATH
    "The fuzz build (clang, -DCIMARL_FUZZ=ON) that the test fuzz.smoke uses")
add_test(NAME fuzz.smoke
         COMMAND bash ${PROJECT_SOURCE_DIR}/bench/fuzz.sh --seconds 3
                 --build-dir ${CIMARL_FUZZ_BUILD_DIR})
set_tests_properties(fuzz.smoke PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77
                     ENVIRONMENT_MODIFICATION "CYCLONEDDS_URI=unset:")

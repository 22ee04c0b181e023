# Tests of spraytop, the operator dashboard. Their names start with "spraytop." so that
# `ctest -R spraytop` runs them all.
function(spraytop_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE spraytop_core sprayd_common GTest::gtest GTest::gtest_main
                        sprayd_warnings)
  target_compile_definitions(${name} PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  set(properties TIMEOUT 120)
  if(ARG_SERIAL)
    # Starts the daemon and a terminal: run alone, not beside another test on a 2-core machine.
    list(APPEND properties RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} TEST_PREFIX "spraytop." DISCOVERY_TIMEOUT 30
                       PROPERTIES ${properties})
endfunction()

# The screen drawn off-screen from a model, read as text; the keys and what they send.
spraytop_test(test_spraytop_screen)

# End to end: spraytop in tmux against the real daemon on the simulated sprayer.
spraytop_test(test_spraytop_e2e SERIAL)
target_link_libraries(test_spraytop_e2e PRIVATE sprayd_client)
target_compile_definitions(test_spraytop_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_spraytop_e2e sprayd spraytop)

# spraytop as an operator uses it: keys typed ahead of replies, a restarted daemon, units.
spraytop_test(test_walk_spraytop)

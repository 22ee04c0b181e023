# Tests of the history database and export.
add_executable(test_history test_history.cpp)
target_link_libraries(test_history PRIVATE sprayd_history GTest::gtest GTest::gtest_main sprayd_warnings)
set_target_properties(test_history PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_history DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
# With the real daemon; timing-sensitive (the control loop's period is checked), so alone.
add_executable(test_history_e2e test_history_e2e.cpp)
target_link_libraries(test_history_e2e PRIVATE sprayd_history sprayd_client GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_history_e2e PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                    SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_history_e2e PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_history_e2e sprayd sprayctl)
gtest_discover_tests(test_history_e2e DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
# The benchmark, once and tiny, so that it cannot rot.
add_test(NAME bench.history_once COMMAND $<TARGET_FILE:spraybench> history --hours 0.002 --realtime-s 0.2 --insert-rows 1000 --json)
set_tests_properties(bench.history_once PROPERTIES PASS_REGULAR_EXPRESSION "\"export_rows\":720" TIMEOUT 120)

# Tests of the spray record: coverage geometry, positions, the job record and its exports.
add_executable(test_coverage test_coverage.cpp)
target_link_libraries(test_coverage PRIVATE sprayd_record GTest::gtest GTest::gtest_main sprayd_warnings)
set_target_properties(test_coverage PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_coverage DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
add_executable(test_field_track test_field_track.cpp)
target_link_libraries(test_field_track PRIVATE sprayd_record sprayd_common GTest::gtest GTest::gtest_main sprayd_warnings)
set_target_properties(test_field_track PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_field_track DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

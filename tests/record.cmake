# Tests of the spray record: coverage geometry, positions, the job record and its exports.
add_executable(test_coverage test_coverage.cpp)
target_link_libraries(test_coverage PRIVATE sprayd_record GTest::gtest GTest::gtest_main sprayd_warnings)
set_target_properties(test_coverage PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_coverage DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
add_executable(test_field_track test_field_track.cpp)
target_link_libraries(test_field_track PRIVATE sprayd_record sprayd_common GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_field_track PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(test_field_track PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_field_track DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
add_executable(test_record_history test_record_history.cpp)
target_link_libraries(test_record_history PRIVATE sprayd_history sprayd_record GTest::gtest GTest::gtest_main sprayd_warnings)
set_target_properties(test_record_history PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_record_history DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
# With the real daemon on the simulated sprayer's field track; timing-sensitive, so alone.
add_executable(test_record_e2e test_record_e2e.cpp ${PROJECT_SOURCE_DIR}/tui/record_fetch.cpp)
target_link_libraries(test_record_e2e PRIVATE sprayd_history sprayd_record sprayd_client GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_record_e2e PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                   SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_record_e2e PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_record_e2e sprayd sprayctl)
gtest_discover_tests(test_record_e2e DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
# The record benchmark, once and tiny, so that it cannot rot.
add_test(NAME bench.record_once COMMAND $<TARGET_FILE:spraybench> record --hours 0.01 --json)
set_tests_properties(bench.record_once PROPERTIES PASS_REGULAR_EXPRESSION "\"geometry_faults\":0.*\"positions\":180" TIMEOUT 120)
# ISOXML task data: the time log's bytes, the task data of a small job, the zip.
add_executable(test_isoxml test_isoxml.cpp)
target_link_libraries(test_isoxml PRIVATE sprayd_record PkgConfig::LIBZIP GTest::gtest GTest::gtest_main sprayd_warnings)
set_target_properties(test_isoxml PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_isoxml DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)
# A field run's ISOXML read back by the isoxml package under node (scripts/setup installs both
# there); skipped with a message when they are absent. The real daemon: alone.
set(SPRAYD_ISOXML_READER_DIR /usr/local/lib/sprayd/isoxml-reader/node_modules CACHE PATH
    "node_modules holding the isoxml package the ISOXML test reads with")
add_executable(test_isoxml_e2e test_isoxml_e2e.cpp)
target_link_libraries(test_isoxml_e2e PRIVATE sprayd_history sprayd_record sprayd_client GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_isoxml_e2e PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                   SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                                                   SPRAYD_ISOXML_READER_DIR="${SPRAYD_ISOXML_READER_DIR}")
set_target_properties(test_isoxml_e2e PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_isoxml_e2e sprayd sprayctl)
gtest_discover_tests(test_isoxml_e2e DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE
                     SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
# spraytop's field view: the coverage picture, the view from a model, and in tmux against the
# real daemon after a field run.
add_executable(test_record_spraytop test_record_spraytop.cpp)
target_link_libraries(test_record_spraytop PRIVATE spraytop_core sprayd_record sprayd_client GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_record_spraytop PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                        SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_record_spraytop PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_record_spraytop sprayd spraytop)
gtest_discover_tests(test_record_spraytop DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)
# The shapefile and report exports, read back by GDAL's ogrinfo and rendered by headless
# Chromium (both installed by scripts/setup).
add_executable(test_shapefile test_shapefile.cpp)
target_link_libraries(test_shapefile PRIVATE sprayd_record sprayd_history GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_shapefile PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_shapefile PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_shapefile sprayctl)
gtest_discover_tests(test_shapefile DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
find_package(PNG REQUIRED)
add_executable(test_report test_report.cpp)
target_link_libraries(test_report PRIVATE sprayd_record sprayd_history PNG::PNG GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_report PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_report PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_report sprayctl)
# Chromium takes a few seconds and both cores: alone.
gtest_discover_tests(test_report DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 200 RUN_SERIAL TRUE)

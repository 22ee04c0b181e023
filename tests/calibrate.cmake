# The commissioning sequence: the fits, the sequence on the simulated sprayer, and sprayctl
# calibrate against the real daemon (docs/CALIBRATE.md).
sprayd_test(test_calibrate_fit)
sprayd_test(test_calibrate_sequence)
# A calibration applied while sprayd runs: the loop's side.
sprayd_daemon_test(test_calibrate_live)
# A calibration takes a minute of real time: its own timeout.
add_executable(test_calibrate_e2e test_calibrate_e2e.cpp)
target_link_libraries(test_calibrate_e2e PRIVATE sprayd_daemon sprayd_common GTest::gtest GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_calibrate_e2e PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_calibrate_e2e PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_calibrate_e2e sprayd sprayctl)
gtest_discover_tests(test_calibrate_e2e DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# spraytop's calibration screen in tmux against the real daemon.
add_executable(test_calibrate_spraytop_e2e test_calibrate_spraytop_e2e.cpp)
target_link_libraries(test_calibrate_spraytop_e2e PRIVATE sprayd_client sprayd_common GTest::gtest
                      GTest::gtest_main sprayd_warnings)
target_compile_definitions(test_calibrate_spraytop_e2e PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
set_target_properties(test_calibrate_spraytop_e2e PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
add_dependencies(test_calibrate_spraytop_e2e sprayd sprayctl spraytop)
gtest_discover_tests(test_calibrate_spraytop_e2e DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# spraytop's calibration screen, drawn off-screen; its keys and what they send.
add_executable(test_calibrate_screen test_calibrate_screen.cpp)
target_link_libraries(test_calibrate_screen PRIVATE spraytop_core sprayd_common GTest::gtest
                      GTest::gtest_main sprayd_warnings)
set_target_properties(test_calibrate_screen PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
gtest_discover_tests(test_calibrate_screen DISCOVERY_TIMEOUT 30)

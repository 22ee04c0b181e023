find_package(GTest REQUIRED)
include(GoogleTest)

# One gtest binary per component; `ctest` runs each test case on its own.
function(sprayd_test name)
  cmake_parse_arguments(ARG "SERIAL" "" "" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE sprayd_common GTest::gtest GTest::gtest_main sprayd_warnings)
  target_compile_definitions(${name} PRIVATE SPRAYD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(ARG_SERIAL)
    # Timing-sensitive: run alone, not beside another test on a 2-core machine.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
  endif()
endfunction()

sprayd_test(test_config)
sprayd_test(test_plant_params)
sprayd_test(test_direction_delay)
sprayd_test(test_duct)
sprayd_test(test_evaluation_model)
sprayd_test(test_reduced_model)
sprayd_test(test_stability)
sprayd_test(test_paper_smc)
sprayd_test(test_sprayd_controller)
sprayd_test(test_sprayd_design)
sprayd_test(test_metrics)
sprayd_test(test_supervisor)
sprayd_test(test_j1939)
sprayd_test(test_candump)
sprayd_test(test_rate)
sprayd_test(test_speed_selector)

# The command lines, as a user runs them.
set(SPRAYCTL $<TARGET_FILE:sprayctl>)
set(SPRAYBENCH $<TARGET_FILE:spraybench>)
add_test(NAME cli.analyze_json COMMAND ${SPRAYCTL} analyze --hmax 0.2 --E 7 --json)
set_tests_properties(cli.analyze_json PROPERTIES PASS_REGULAR_EXPRESSION
  "\"e_max_lmi_analytic\":5\\.0,\"e_max_theorem2\":7\\.85398.*\"stable\":true")
add_test(NAME cli.analyze_unstable COMMAND ${SPRAYCTL} analyze --hmax 0.23 --E 7 --json)
set_tests_properties(cli.analyze_unstable PROPERTIES PASS_REGULAR_EXPRESSION "\"stable\":false")
add_test(NAME cli.analyze_theorem4 COMMAND ${SPRAYCTL} analyze --hmax 0.2 --E 4 --c0 2 --c1 2.72 --delta-max 0.36)
set_tests_properties(cli.analyze_theorem4 PROPERTIES PASS_REGULAR_EXPRESSION "e_max_theorem4 +5\\.236 1/s")
add_test(NAME cli.analyze_text COMMAND ${SPRAYCTL} analyze --hmax 0.2 --E 7)
set_tests_properties(cli.analyze_text PROPERTIES PASS_REGULAR_EXPRESSION
  "e_max_theorem2 +7\\.854.*e_max_lmi_analytic +5 .*dominant_root +-0\\.408.*stable +yes")
add_test(NAME cli.analyze_bad_hmax COMMAND ${SPRAYCTL} analyze --hmax -1 --E 7)
set_tests_properties(cli.analyze_bad_hmax PROPERTIES PASS_REGULAR_EXPRESSION "--hmax")
add_test(NAME cli.analyze_bad_exit COMMAND ${SPRAYCTL} analyze --hmax -1 --E 7)
set_tests_properties(cli.analyze_bad_exit PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.analyze_theorem4_needs_all COMMAND ${SPRAYCTL} analyze --hmax 0.2 --c0 2)
set_tests_properties(cli.analyze_theorem4_needs_all PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli.analyze_theorem4_bad_delta COMMAND ${SPRAYCTL} analyze --hmax 0.2 --c0 2.72 --c1 2.72 --delta-max 0.1)
set_tests_properties(cli.analyze_theorem4_bad_delta PROPERTIES PASS_REGULAR_EXPRESSION "\\(42\\)")

add_test(NAME cli.sim_csv COMMAND ${SPRAYBENCH} sim --step 2:3 --duration 0.05 --csv)
set_tests_properties(cli.sim_csv PROPERTIES PASS_REGULAR_EXPRESSION
  "^t,setpoint_bar,pressure_bar,valve_deg,voltage_v\n0\\.000,2\\.0000,")
add_test(NAME cli.sim_hold COMMAND ${SPRAYBENCH} sim --hold-deg 71.457 --duration 2 --every 500)
set_tests_properties(cli.sim_hold PROPERTIES PASS_REGULAR_EXPRESSION "mean pressure over the last 0\\.5 s 3\\.0")
add_test(NAME cli.sim_bad_step COMMAND ${SPRAYBENCH} sim --step 2-3)
set_tests_properties(cli.sim_bad_step PROPERTIES PASS_REGULAR_EXPRESSION "A:B")
add_test(NAME cli.sim_bad_controller COMMAND ${SPRAYBENCH} sim --controller nope --duration 0.01)
set_tests_properties(cli.sim_bad_controller PROPERTIES PASS_REGULAR_EXPRESSION "known controllers: sprayd, paper-smc")
# --config is read: the shipped file is the built-in plant (3.00 bar at 71.457 deg), a boom
# with half the nozzles reads 4.38 bar at the same angle.
add_test(NAME cli.sim_config COMMAND ${SPRAYBENCH} sim --config ${PROJECT_SOURCE_DIR}/etc/sprayd.toml --hold-deg 71.457 --duration 2 --every 500)
set_tests_properties(cli.sim_config PROPERTIES PASS_REGULAR_EXPRESSION "mean pressure over the last 0\\.5 s 3\\.00")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/half_boom.toml "[plant.nozzle]\ncount = 24\n")
add_test(NAME cli.sim_config_applied COMMAND ${SPRAYBENCH} sim --config ${CMAKE_CURRENT_BINARY_DIR}/half_boom.toml --hold-deg 71.457 --duration 2 --every 500)
set_tests_properties(cli.sim_config_applied PROPERTIES PASS_REGULAR_EXPRESSION "mean pressure over the last 0\\.5 s 4\\.38")
# Benchmarks run once, tiny, so they cannot rot.
add_test(NAME bench.micro_once COMMAND ${SPRAYBENCH} micro --benchmark_min_time=0.001)
set_tests_properties(bench.micro_once PROPERTIES PASS_REGULAR_EXPRESSION "BM_EvaluationModelSecond.*BM_PaperSmcUpdate")

# Components of the daemon.
function(sprayd_daemon_test name)
  sprayd_test(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE sprayd_daemon)
endfunction()
sprayd_daemon_test(test_rt_loop SERIAL)
# It replaces the global operator new/delete to count allocations.
target_compile_options(test_rt_loop PRIVATE -Wno-mismatched-new-delete)
sprayd_daemon_test(test_can_plant_io)
# The request table against docs/PROTOCOL.md.
sprayd_daemon_test(test_requests)
sprayd_daemon_test(test_time_base)
sprayd_daemon_test(test_history_bridge)

# End to end: the real daemon on the simulated sprayer.
sprayd_daemon_test(test_e2e SERIAL)
target_link_libraries(test_e2e PRIVATE sprayd_client)
target_compile_definitions(test_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_e2e sprayd sprayctl)
# End to end: the control socket's edges and abuse.
sprayd_daemon_test(test_e2e_edges SERIAL)
target_compile_definitions(test_e2e_edges PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_e2e_edges sprayd)
sprayd_daemon_test(test_e2e_abuse SERIAL)
target_compile_definitions(test_e2e_abuse PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_e2e_abuse sprayd)
# End to end: the first day in the field (the simulator's first screen, logging, paths).
sprayd_daemon_test(test_e2e_field SERIAL)
target_compile_definitions(test_e2e_field PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_e2e_field sprayd)
sprayd_daemon_test(test_notify SERIAL)
target_compile_definitions(test_notify PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_notify sprayd)

# systemd and packaging.
add_test(NAME systemd.verify_unit
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd_verify.sh ${CMAKE_BINARY_DIR}/systemd/sprayd.service $<TARGET_FILE:sprayd>)
add_test(NAME install.fhs_and_deb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh ${CMAKE_BINARY_DIR})
set_tests_properties(install.fhs_and_deb PROPERTIES TIMEOUT 300)
add_test(NAME bench.rt_once COMMAND ${SPRAYBENCH} rt --duration 0.3 --watchers 4 --status-requests 20 --no-rt --json)
set_tests_properties(bench.rt_once PROPERTIES PASS_REGULAR_EXPRESSION "\"status_rtt_us\"" TIMEOUT 120 RUN_SERIAL TRUE)
sprayd_daemon_test(test_can_speed)
add_test(NAME cli.sprayctl_set_usage COMMAND ${SPRAYCTL} --socket /nonexistent/s.sock set speed fast)
set_tests_properties(cli.sprayctl_set_usage PROPERTIES PASS_REGULAR_EXPRESSION "speed: \"fast\" is not a number")

include(${CMAKE_CURRENT_SOURCE_DIR}/control.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/spraytop.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/history.cmake)
# The GPS speed: a real gpsd, fed by gpsfake.
sprayd_daemon_test(test_gpsd_speed SERIAL)
target_link_libraries(test_gpsd_speed PRIVATE sprayd_client)
target_compile_definitions(test_gpsd_speed PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_gpsd_speed sprayd)
# The position from a real gpsd, fed by gpsfake, alone and in the daemon.
sprayd_daemon_test(test_gpsd_position SERIAL)
target_link_libraries(test_gpsd_position PRIVATE sprayd_client)
target_compile_definitions(test_gpsd_position PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_gpsd_position sprayd)
add_test(NAME cli.sprayd_bad_replay_rate COMMAND $<TARGET_FILE:sprayd> --sim --no-rt --socket /nonexistent/s.sock
         --speed-replay ${PROJECT_SOURCE_DIR}/etc/sprayd.toml --speed-replay-rate fast)
set_tests_properties(cli.sprayd_bad_replay_rate PROPERTIES PASS_REGULAR_EXPRESSION "neither a factor from 0.1 to 1000 nor \"max\"")

# How the daemon ends: signals and an exception on the io thread, in-process and end to end.
sprayd_daemon_test(test_lifecycle)
sprayd_daemon_test(test_signals_e2e SERIAL)
target_link_libraries(test_signals_e2e PRIVATE sprayd_client)
target_compile_definitions(test_signals_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_signals_e2e sprayd)
sprayd_daemon_test(test_daemon_config)
target_compile_definitions(test_daemon_config PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_daemon_config sprayd)
sprayd_daemon_test(test_log)
sprayd_daemon_test(test_field_defaults)
sprayd_daemon_test(test_auth)
# The first day's rough edges: the clients and the daemon as an operator and a script meet them.
sprayd_daemon_test(test_field_e2e SERIAL)
target_link_libraries(test_field_e2e PRIVATE sprayd_client)
target_compile_definitions(test_field_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_field_e2e sprayd sprayctl)
sprayd_daemon_test(test_field_alarms_e2e SERIAL)
target_link_libraries(test_field_alarms_e2e PRIVATE sprayd_client)
target_compile_definitions(test_field_alarms_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_field_alarms_e2e sprayd sprayctl)
# End to end: the boom switched off from a high pressure closes without overpressure.
sprayd_daemon_test(test_boom_switch_e2e SERIAL)
target_compile_definitions(test_boom_switch_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_boom_switch_e2e sprayd)
# End to end: the gain bound on the design in use (a stored calibration, then forgotten).
sprayd_daemon_test(test_gain_bound_e2e)
target_compile_definitions(test_gain_bound_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_gain_bound_e2e sprayd)
# Every program answers --version, and a usage error exits 2 (not CLI11's own 105-109).
foreach(prog sprayd sprayctl spraytop spraybench)
  add_test(NAME cli.${prog}_version COMMAND $<TARGET_FILE:${prog}> --version)
  set_tests_properties(cli.${prog}_version PROPERTIES PASS_REGULAR_EXPRESSION "^${prog} 0\\.1\\.0")
endforeach()
add_test(NAME cli.sprayctl_typo_suggests COMMAND ${SPRAYCTL} staus)
set_tests_properties(cli.sprayctl_typo_suggests PROPERTIES PASS_REGULAR_EXPRESSION "did you mean \"status\"\\?")
add_test(NAME cli.usage_exits_2 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_usage_exit.sh ${CMAKE_BINARY_DIR}/bin)
add_test(NAME readme.first_session
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_first_session.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(readme.first_session PROPERTIES TIMEOUT 150 RUN_SERIAL TRUE)
# On a journal of its own (a private mount namespace): native entries with sprayd's fields.
add_test(NAME journal.native_fields
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_journal_e2e.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(journal.native_fields PROPERTIES TIMEOUT 90 SKIP_RETURN_CODE 77)
# The .deb's maintainer scripts run under sh with stubs: the calls Debian policy asks for.
add_test(NAME install.maintainer_scripts
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_field_maintscripts.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(install.maintainer_scripts PROPERTIES TIMEOUT 60 SKIP_RETURN_CODE 77)
include(${CMAKE_CURRENT_SOURCE_DIR}/calibrate.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/record.cmake)

# sprayctl as a new user types it (a socket path that is not a socket, missing words, units).
sprayd_daemon_test(test_walk_sprayctl SERIAL)
target_compile_definitions(test_walk_sprayctl PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk_sprayctl sprayd sprayctl)

# sprayd.toml's mistakes as --check-config names them (file, line, key, value, allowed).
sprayd_test(test_walk_config)
target_compile_definitions(test_walk_config PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk_config sprayd)

# The first day again: an export right after a job stops, config errors, units in the output.
sprayd_test(test_walk2_export)
target_compile_definitions(test_walk2_export PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk2_export sprayd sprayctl)
sprayd_test(test_walk2_config)
target_compile_definitions(test_walk2_config PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk2_config sprayd)
sprayd_test(test_walk2_calibration SERIAL)
target_compile_definitions(test_walk2_calibration PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk2_calibration sprayd sprayctl spraytop)
sprayd_test(test_walk2_sprayctl)
target_compile_definitions(test_walk2_sprayctl PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk2_sprayctl sprayd sprayctl)
target_link_libraries(test_walk2_sprayctl PRIVATE sprayd_client)
sprayd_test(test_walk2_spraytop SERIAL)
target_compile_definitions(test_walk2_spraytop PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_walk2_spraytop sprayd sprayctl spraytop)

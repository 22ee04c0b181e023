# Tests of the controllers and the control benchmark.
sprayd_test(test_control_benchmark)
sprayd_test(test_pid_valvecal)

# The benchmark runs once, short, so it cannot rot: every controller, every scenario, JSON.
add_test(NAME bench.control_once COMMAND ${SPRAYBENCH} control --quick --json)
set_tests_properties(bench.control_once PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION
  "^\\{\"scenario\":\"step\",\"results\":\\[\\{\"controller\":\"paper-smc\",\"settle_s\":[^,]+,\"overshoot_pct\":[^,]+,\"steady_state_error_pct\":[^,]+,\"reversals_per_s\":[^,]+,\"iae\":.*\"scenario\":\"sections\".*\"scenario\":\"field\".*\"area_within_5_pct\".*\"scenario\":\"robust\".*\"controller\":\"oracle\"")
add_test(NAME bench.control_table COMMAND ${SPRAYBENCH} control --quick --scenario step --controller sprayd --controller oracle)
set_tests_properties(bench.control_table PROPERTIES PASS_REGULAR_EXPRESSION
  "### step.*\\| controller \\| settle_s \\|.*\\| sprayd \\| 0\\.[0-9]+ \\|.*\\| oracle \\| 0\\.[0-9]+ \\|")
sprayd_test(test_sprayd_regressions)
# The daemon in rate mode on a valve that is not the design's.
sprayd_daemon_test(test_sprayd_rate_e2e SERIAL)
target_link_libraries(test_sprayd_rate_e2e PRIVATE sprayd_client)
target_compile_definitions(test_sprayd_rate_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_sprayd_rate_e2e sprayd)

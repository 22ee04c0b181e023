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

# Any plant from a file: the true plant of every controller from [plant], the design unchanged.
# With 0.32 s delays (0.23 / 0.15 s in Table II) even the oracle settles 2 -> 3 bar later than
# its 0.525 s on the Table II plant.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/slow_mount.toml
  "[plant.valve]\ndelay_closing_s = 0.32\ndelay_opening_s = 0.32\n")
add_test(NAME bench.control_config COMMAND ${SPRAYBENCH} control --quick --scenario step --controller oracle
  --json --config ${CMAKE_CURRENT_BINARY_DIR}/slow_mount.toml)
set_tests_properties(bench.control_config PROPERTIES PASS_REGULAR_EXPRESSION
  "\"settle_up_s\":(0\\.[6-9]|[1-9])")
add_test(NAME cli.sim_oracle COMMAND ${SPRAYBENCH} sim --controller oracle --step 2:3 --duration 3 --every 100000)
set_tests_properties(cli.sim_oracle PROPERTIES PASS_REGULAR_EXPRESSION
  "oracle on the full model, 2 -> 3 bar at t = 1 s: settled \\(\\+-2 %, 50 ms mean\\) 0\\.5")

# The population once, tiny: two plants, the short field, sprayd and a baseline against the
# oracle, whose ratio to itself must be 1.
add_test(NAME bench.control_population COMMAND ${SPRAYBENCH} control --scenario population --plants 2 --quick
  --controller sprayd --controller pid --controller oracle --json)
set_tests_properties(bench.control_population PROPERTIES TIMEOUT 120 PASS_REGULAR_EXPRESSION
  "^\\{\"scenario\":\"population\",\"results\":\\[\\{\"controller\":\"sprayd\",\"settle_s\":[^,]+,.*\"settled_pct\":[^,]+,\"settle_ratio_median\":[^,]+,\"settle_ratio_worst\":[^,]+,\"stuck_runs\":[0-9.]+,.*\"cells_at_least_baselines_pct\":[0-9.]+,\"plants_area_5_at_least_best_baseline_pct\":[0-9.]+.*\\{\"controller\":\"pid\".*\"cells_at_least_baselines_pct\":null.*\\{\"controller\":\"oracle\".*\"settled_pct\":100\\.0,\"settle_ratio_median\":1\\.0,\"settle_ratio_worst\":1\\.0,\"stuck_runs\":0\\.0,")

# The oracle is the limit only for moves without a reversal: one overshoot-and-return pulse
# (14 V for 134 ms, -14 V for 54 ms) settles 2 -> 3 bar well before the oracle's 0.525 s.
add_test(NAME cli.sim_pulse COMMAND ${SPRAYBENCH} sim --pulse 14:134 --pulse -14:54 --step 2:3 --duration 4 --every 100000)
set_tests_properties(cli.sim_pulse PROPERTIES PASS_REGULAR_EXPRESSION
  "the pulses settle at 3 bar \\(\\+-2 %, 50 ms mean\\) 0\\.3[0-9]+ s after t = 1 s")
add_test(NAME cli.sim_bad_pulse COMMAND ${SPRAYBENCH} sim --pulse 14)
set_tests_properties(cli.sim_bad_pulse PROPERTIES PASS_REGULAR_EXPRESSION "V:MS")

# The ways sprayd's controller once failed, through the supervisor as the daemon runs it.
sprayd_test(test_sprayd_regressions)
# Steps that crept or hunted on plants of the population (seed 4711), as the benchmark runs them.
sprayd_test(test_sprayd_creep)
# Sections closing at a high pressure on plants of the population: under the limit.
sprayd_test(test_boom_switch)
sprayd_test(test_sprayd_timing)
sprayd_test(test_sprayd_ripple_limit)
sprayd_test(test_ripple_period)
# The daemon in rate mode on a valve that is not the design's.
sprayd_daemon_test(test_sprayd_rate_e2e SERIAL)
target_link_libraries(test_sprayd_rate_e2e PRIVATE sprayd_client)
target_compile_definitions(test_sprayd_rate_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_sprayd_rate_e2e sprayd)

# Every estimate follows the voltage actually applied (the supervisor's opening on overpressure,
# the operator's jog), and a restart with a restored set-point trips no overpressure.
sprayd_daemon_test(test_sprayd_follow)
# The daemon restarted with a restored set-point of 3.5 bar: no overpressure.
sprayd_daemon_test(test_sprayd_restart_e2e SERIAL)
target_link_libraries(test_sprayd_restart_e2e PRIVATE sprayd_client)
target_compile_definitions(test_sprayd_restart_e2e PRIVATE SPRAYD_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_sprayd_restart_e2e sprayd)

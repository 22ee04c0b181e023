// Step-response figures as the benchmark reports them (docs/BENCHMARKS.md, docs/CONTROL.md).
#pragma once

#include <optional>
#include <vector>

namespace sprayd::sim {

struct Trace {
    std::vector<double> t_s;
    std::vector<double> pressure_pa;
    std::vector<double> setpoint_pa;  // where the figure needs it (tracking_error_pct)
};

/// The first time after `t_from` from which the moving mean of the pressure over `window_s`
/// stays within +-`band` (relative) of `target_pa` until the end of the trace; nullopt if it
/// never settles. The mean is taken over the window ending at each time.
std::optional<double> settle_time(const Trace& tr, double t_from, double target_pa,
                                  double band = 0.02, double window_s = 0.05);

/// Mean pressure over [t0, t1].
double mean_pressure(const Trace& tr, double t0, double t1);

/// Largest excursion beyond the target in the direction of the step after `t_from`, relative
/// to the step size, in percent (0 if none).
double overshoot_pct(const Trace& tr, double t_from, double from_pa, double target_pa,
                     double window_s = 0.05);

/// A set-point step held from `t_step` to `t_end` (one cell of the population benchmark).
struct StepFigures {
    /// From `t_step`: the time after which the moving mean stays within +-`band` of the target
    /// until `t_end`, seen inside for at least a window; nullopt if it never does.
    std::optional<double> settle_s;
    double overshoot_pct = 0.0;  // beyond the target, % of the step
};
StepFigures step_figures(const Trace& tr, double t_step, double t_end, double from_pa, double to_pa,
                         double band = 0.02, double window_s = 0.05);

/// A run is stuck when it is still more than 2 % off 10 s after the change (a step, or the end
/// of a ramp): no settling that slow is regulation.
inline constexpr double kStuckAfterS = 10.0;
inline constexpr double kStuckBandPct = 2.0;

/// Mean error over the `mean_s` ending `after_s` after `t_change`, % of `target_pa` (signed);
/// nullopt if the trace ends before that.
std::optional<double> error_after_pct(const Trace& tr, double t_change, double target_pa,
                                      double after_s = kStuckAfterS, double mean_s = 0.5);
/// Whether a run with that error is stuck; a run too short to tell is stuck.
bool stuck(const std::optional<double>& error_after_pct);

/// A settle time as a ratio to the oracle's on the same plant and step: +infinity if it never
/// settled; nullopt if the oracle did not settle either (no yardstick).
std::optional<double> settle_ratio(const std::optional<double>& settle_s,
                                   const std::optional<double>& oracle_settle_s);

/// Mean of abs(moving mean - set-point) over [t0, t1], % of the set-point (`tr.setpoint_pa`).
double tracking_error_pct(const Trace& tr, double t0, double t1, double window_s = 0.05);

}  // namespace sprayd::sim

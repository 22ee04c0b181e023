// Step-response figures as the benchmark reports them (SPEC.md section 10).
#pragma once

#include <optional>
#include <vector>

namespace sprayd::sim {

struct Trace {
    std::vector<double> t_s;
    std::vector<double> pressure_pa;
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

}  // namespace sprayd::sim

#include "sim/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace sprayd::sim {

namespace {
// Moving mean over the window ending at each sample (prefix sums).
std::vector<double> moving_mean(const Trace& tr, double window_s) {
    const std::size_t n = tr.t_s.size();
    std::vector<double> prefix(n + 1, 0.0), out(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
        prefix[i + 1] = prefix[i] + tr.pressure_pa[i];
    std::size_t j = 0;
    for (std::size_t i = 0; i < n; ++i) {
        while (tr.t_s[i] - tr.t_s[j] >= window_s)
            ++j;
        out[i] = (prefix[i + 1] - prefix[j]) / static_cast<double>(i + 1 - j);
    }
    return out;
}
}  // namespace

std::optional<double> settle_time(const Trace& tr, double t_from, double target_pa, double band,
                                  double window_s) {
    const auto mm = moving_mean(tr, window_s);
    std::optional<double> settled;
    for (std::size_t i = 0; i < mm.size(); ++i) {
        if (tr.t_s[i] < t_from) continue;
        const bool inside = std::abs(mm[i] - target_pa) <= band * std::abs(target_pa);
        if (inside && !settled) settled = tr.t_s[i];
        if (!inside) settled.reset();
    }
    return settled;
}

double mean_pressure(const Trace& tr, double t0, double t1) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < tr.t_s.size(); ++i) {
        if (tr.t_s[i] >= t0 && tr.t_s[i] <= t1) {
            sum += tr.pressure_pa[i];
            ++n;
        }
    }
    return n > 0 ? sum / static_cast<double>(n) : std::numeric_limits<double>::quiet_NaN();
}

double overshoot_pct(const Trace& tr, double t_from, double from_pa, double target_pa,
                     double window_s) {
    const auto mm = moving_mean(tr, window_s);
    const double dir = target_pa >= from_pa ? 1.0 : -1.0;
    double worst = 0.0;
    for (std::size_t i = 0; i < mm.size(); ++i) {
        if (tr.t_s[i] < t_from) continue;
        worst = std::max(worst, dir * (mm[i] - target_pa));
    }
    const double step = std::abs(target_pa - from_pa);
    return step > 0.0 ? 100.0 * worst / step : 0.0;
}

}  // namespace sprayd::sim

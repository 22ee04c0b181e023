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

StepFigures step_figures(const Trace& tr, double t_step, double t_end, double from_pa, double to_pa,
                         double band, double window_s) {
    const auto mm = moving_mean(tr, window_s);
    StepFigures f;
    const double dir = to_pa >= from_pa ? 1.0 : -1.0;
    double worst = 0.0;
    std::optional<double> inside_since;
    double last_t = t_step;
    for (std::size_t i = 0; i < mm.size(); ++i) {
        if (tr.t_s[i] < t_step) continue;
        if (tr.t_s[i] >= t_end) break;
        last_t = tr.t_s[i];
        worst = std::max(worst, dir * (mm[i] - to_pa));
        if (std::abs(mm[i] - to_pa) <= band * std::abs(to_pa)) {
            if (!inside_since) inside_since = tr.t_s[i];
        } else {
            inside_since.reset();
        }
    }
    // A hold that ends on the way in is not settled.
    if (inside_since && last_t - *inside_since >= window_s) f.settle_s = *inside_since - t_step;
    const double step = std::abs(to_pa - from_pa);
    f.overshoot_pct = step > 0.0 ? 100.0 * worst / step : 0.0;
    return f;
}

std::optional<double> error_after_pct(const Trace& tr, double t_change, double target_pa,
                                      double after_s, double mean_s) {
    const double t1 = t_change + after_s;
    if (tr.t_s.empty() || tr.t_s.back() < t1 - 0.5 * mean_s) return std::nullopt;
    const double mean = mean_pressure(tr, t1 - mean_s, t1);
    if (std::isnan(mean) || target_pa == 0.0) return std::nullopt;
    return 100.0 * (mean / target_pa - 1.0);
}

bool stuck(const std::optional<double>& error_after_pct) {
    return !error_after_pct || std::abs(*error_after_pct) > kStuckBandPct;
}

std::optional<double> settle_ratio(const std::optional<double>& settle_s,
                                   const std::optional<double>& oracle_settle_s) {
    if (!oracle_settle_s || *oracle_settle_s <= 0.0) return std::nullopt;
    if (!settle_s) return std::numeric_limits<double>::infinity();
    return *settle_s / *oracle_settle_s;
}

double tracking_error_pct(const Trace& tr, double t0, double t1, double window_s) {
    const auto mm = moving_mean(tr, window_s);
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < mm.size() && i < tr.setpoint_pa.size(); ++i) {
        if (tr.t_s[i] < t0 || tr.t_s[i] > t1 || tr.setpoint_pa[i] == 0.0) continue;
        sum += std::abs(mm[i] - tr.setpoint_pa[i]) / std::abs(tr.setpoint_pa[i]);
        ++n;
    }
    return n > 0 ? 100.0 * sum / static_cast<double>(n) : 0.0;
}

}  // namespace sprayd::sim

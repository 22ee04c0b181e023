#include "calibrate/ripple_mean.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "calibrate/fit.hpp"
#include "model/plant_params.hpp"

namespace sprayd::calibrate {

namespace {

constexpr int kStepsPerPeriod = 200;
constexpr int kAveragedPeriods = 4;

struct Periodic {
    double mean_bar = 0.0;
    double amplitude_bar = 0.0;  // of the base harmonic at the transducer
    double phase_rad = 0.0;      // ... its phase: cos(2 pi f t - phase), the shaft at 0 at t = 0
};

// The node's pressure p (bar) through the accumulator (8)-(10), in the flow balance (11)
// relative to the pump's mean flow: the pump's (12), the return's at the node, the nozzles' (13)
// at the hose's far end (y, which the transducer also sees) and the relief valve's:
//   dp/dt = 2 p / tau(p) * (q(t) - (1/s_map - 1/a) sqrt(p) - sqrt(y)/a - relief(p)),
// the return's conductance set so that a steady flow holds p at s_map^2. RK4.
Periodic simulate_periods(double s_map, const RippleCircuit& c) {
    const model::CheckValveParams relief;
    const double inv_a = c.alpha_sqrt_bar > 0.0 ? 1.0 / c.alpha_sqrt_bar : 0.0;
    const double g_return = std::max(0.0, 1.0 / s_map - inv_a);
    const double w = 2.0 * std::numbers::pi * c.hose_hz;
    const double period_s = 1.0 / c.ripple_hz;
    const double h = period_s / kStepsPerPeriod;
    const double lag_ref = accumulator_lag_factor(c.lag_at_bar);
    auto pump = [&](double t) {  // (12): |sin| at half the ripple's frequency
        const double s = std::abs(std::sin(std::numbers::pi * c.ripple_hz * t));
        return 1.0 + c.ripple_depth * (std::numbers::pi / 2.0 * s - 1.0);
    };
    auto f = [&](double t, double p, double y, double v, double& dp, double& dy, double& dv) {
        const double pp = std::max(1e-3, p);
        const double tau = c.lag_s * accumulator_lag_factor(pp) / lag_ref;
        const double q_relief = std::max(0.0, pp - relief.crack_bar) /
                                relief.full_flow_overpressure_bar;
        const double q = pump(t) - g_return * std::sqrt(pp) -
                         std::sqrt(std::max(0.0, y)) * inv_a - q_relief;  // (11)
        dp = 2.0 * pp / tau * q;
        dy = v;
        dv = w * w * (p - y) - 2.0 * c.hose_damping * w * v;  // (6)-(7)
    };
    // Settle: the mean moves with the accumulator's lag, the hose with its own.
    const double settle_s = 8.0 * std::max(c.lag_s, 1.0 / std::max(1.0, c.hose_hz)) + period_s;
    const int settle_periods = static_cast<int>(std::ceil(settle_s / period_s));
    const int total = (settle_periods + kAveragedPeriods) * kStepsPerPeriod;
    double p = s_map * s_map, y = p, v = 0.0, sum = 0.0, cs = 0.0, sn = 0.0;
    int n = 0;
    for (int i = 0; i < total; ++i) {
        const double t = i * h;
        if (i >= settle_periods * kStepsPerPeriod) {
            const double ph = 2.0 * std::numbers::pi * c.ripple_hz * t;
            sum += y, cs += y * std::cos(ph), sn += y * std::sin(ph), ++n;
        }
        double a1, b1, c1, a2, b2, c2, a3, b3, c3, a4, b4, c4;
        f(t, p, y, v, a1, b1, c1);
        f(t + h / 2, p + h / 2 * a1, y + h / 2 * b1, v + h / 2 * c1, a2, b2, c2);
        f(t + h / 2, p + h / 2 * a2, y + h / 2 * b2, v + h / 2 * c2, a3, b3, c3);
        f(t + h, p + h * a3, y + h * b3, v + h * c3, a4, b4, c4);
        p += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
        y += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
        v += h / 6 * (c1 + 2 * c2 + 2 * c3 + c4);
    }
    Periodic out;
    out.mean_bar = sum / n;
    out.amplitude_bar = 2.0 * std::hypot(cs, sn) / n;
    out.phase_rad = std::atan2(sn, cs);
    return out;
}

bool usable(double s_map, const RippleCircuit& c) {
    return c.ripple_hz > 0.0 && c.lag_s > 0.0 && s_map > 0.1 && c.hose_hz > 0.0 &&
           c.ripple_depth > 0.0;
}

}  // namespace

double ripple_mean_ratio(double s_map, const RippleCircuit& c) {
    if (!usable(s_map, c)) return 1.0;
    return std::sqrt(std::max(0.0, simulate_periods(s_map, c).mean_bar)) / s_map;
}

double ripple_amplitude_bar(double s_map, const RippleCircuit& c) {
    if (!usable(s_map, c)) return 0.0;
    return simulate_periods(s_map, c).amplitude_bar;
}

double pump_phase_rad(std::span<const double> raw_bar, double dt_s, double s_map,
                      const RippleCircuit& c) {
    const auto n = static_cast<Eigen::Index>(raw_bar.size());
    if (!usable(s_map, c) || n < 8) return 0.0;
    // The transducer's base harmonic in the record, on a line (the hold may still drift).
    Eigen::MatrixXd A(n, 4);
    Eigen::VectorXd y(n);
    const double w = 2.0 * std::numbers::pi * c.ripple_hz;
    for (Eigen::Index i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) * dt_s;
        A(i, 0) = 1.0, A(i, 1) = t, A(i, 2) = std::cos(w * t), A(i, 3) = std::sin(w * t);
        y(i) = raw_bar[static_cast<std::size_t>(i)];
    }
    const Eigen::VectorXd x = A.colPivHouseholderQr().solve(y);
    const double measured = std::atan2(x(3), x(2));
    // The shaft at phi shifts the model's harmonic by 2 phi: 2 phi = model's - measured.
    const double model = simulate_periods(s_map, c).phase_rad;
    return std::remainder(0.5 * (model - measured), std::numbers::pi);
}

}  // namespace sprayd::calibrate

#include "calibrate/fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "model/plant_params.hpp"

namespace sprayd::calibrate {

namespace {

Eigen::MatrixXd jacobian(const Residuals& f, const Eigen::VectorXd& theta,
                         const Eigen::VectorXd& step, const Eigen::Index n) {
    Eigen::MatrixXd J(n, theta.size());
    Eigen::VectorXd up(n), down(n);
    for (Eigen::Index j = 0; j < theta.size(); ++j) {
        Eigen::VectorXd a = theta, b = theta;
        a(j) += step(j);
        b(j) -= step(j);
        f(a, up);
        f(b, down);
        J.col(j) = (up - down) / (2.0 * step(j));
    }
    return J;
}

}  // namespace

NlsResult gauss_newton(const Residuals& f, Eigen::VectorXd theta, const Eigen::VectorXd& step,
                       const Project& project, int max_iterations) {
    NlsResult out;
    Eigen::VectorXd r;
    f(theta, r);
    const Eigen::Index n = r.size(), p = theta.size();
    if (n <= p) {
        out.theta = theta;
        out.problem = "too few points (" + std::to_string(n) + ") for " + std::to_string(p) +
                      " unknowns";
        return out;
    }
    double ssr = r.squaredNorm();
    double lambda = 1e-6;
    Eigen::MatrixXd J;
    for (int it = 0; it < max_iterations; ++it) {
        J = jacobian(f, theta, step, n);
        const Eigen::MatrixXd JtJ = J.transpose() * J;
        const Eigen::VectorXd g = J.transpose() * r;
        bool improved = false;
        for (int tries = 0; tries < 12 && !improved; ++tries) {
            Eigen::MatrixXd A = JtJ;
            A.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-30);
            Eigen::VectorXd cand = theta - A.ldlt().solve(g);
            if (project) project(cand);
            Eigen::VectorXd rc;
            f(cand, rc);
            const double s = rc.squaredNorm();
            if (std::isfinite(s) && s <= ssr) {
                const double gain = ssr - s;
                theta = cand;
                r = rc;
                ssr = s;
                lambda = std::max(lambda / 10.0, 1e-12);
                improved = true;
                if (gain <= 1e-12 * (ssr + 1e-300)) it = max_iterations;  // converged
            } else {
                lambda *= 10.0;
            }
        }
        if (!improved) break;
    }
    J = jacobian(f, theta, step, n);
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const double sigma2 = ssr / static_cast<double>(n - p);
    out.theta = theta;
    out.rms = std::sqrt(ssr / static_cast<double>(n));
    // Whether the data tells the unknowns apart is a property of their correlations, not of
    // their units: judge J^T J scaled to unit diagonal.
    const Eigen::VectorXd d = JtJ.diagonal().cwiseSqrt();
    if (!(d.minCoeff() > 0.0) || !d.allFinite()) {
        out.problem = "the data does not tell the unknowns apart (an unknown the data does not "
                      "depend on)";
        return out;
    }
    const Eigen::MatrixXd C = d.cwiseInverse().asDiagonal() * JtJ * d.cwiseInverse().asDiagonal();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(C);
    if (!(es.eigenvalues().minCoeff() > 1e-10 * es.eigenvalues().maxCoeff())) {
        out.problem = "the data does not tell the unknowns apart (a singular fit)";
        return out;
    }
    out.covariance = sigma2 * (d.cwiseInverse().asDiagonal() * C.inverse() *
                               d.cwiseInverse().asDiagonal());
    out.ok = true;
    return out;
}

std::vector<double> moving_mean(std::span<const double> x, std::size_t window) {
    std::vector<double> out(x.size());
    const std::size_t w = std::max<std::size_t>(1, window);
    double sum = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        sum += x[i];
        if (i >= w) sum -= x[i - w];
        out[i] = sum / static_cast<double>(std::min(i + 1, w));
    }
    return out;
}

RippleFit fit_ripple(std::span<const double> x, double dt_s, double min_hz, double max_hz) {
    RippleFit out;
    const auto n = static_cast<Eigen::Index>(x.size());
    if (n < 200) {
        out.hz = Estimate::refuse("too short a record to see the ripple");
        return out;
    }
    // Detrend: the hold may still drift a little.
    Eigen::MatrixXd A(n, 2);
    Eigen::VectorXd y(n);
    for (Eigen::Index i = 0; i < n; ++i) {
        A(i, 0) = 1.0;
        A(i, 1) = static_cast<double>(i) * dt_s;
        y(i) = x[static_cast<std::size_t>(i)];
    }
    const Eigen::VectorXd trend = A.colPivHouseholderQr().solve(y);
    const Eigen::VectorXd d = y - A * trend;
    // Least squares of one line at f: the power it explains.
    auto line = [&](double f, Eigen::Vector2d& ab) {
        Eigen::MatrixXd B(n, 2);
        for (Eigen::Index i = 0; i < n; ++i) {
            const double ph = 2.0 * std::numbers::pi * f * static_cast<double>(i) * dt_s;
            B(i, 0) = std::cos(ph);
            B(i, 1) = std::sin(ph);
        }
        ab = (B.transpose() * B).ldlt().solve(B.transpose() * d);
        return (B * ab).squaredNorm();
    };
    double best_f = min_hz, best_p = -1.0;
    std::vector<double> powers;
    Eigen::Vector2d ab;
    for (double f = min_hz; f <= max_hz; f += 0.1) {
        const double p = line(f, ab);
        powers.push_back(p);
        if (p > best_p) {
            best_p = p;
            best_f = f;
        }
    }
    // Golden-section refinement around the best grid point.
    double lo = best_f - 0.1, hi = best_f + 0.1;
    const double g = (std::sqrt(5.0) - 1.0) / 2.0;
    for (int k = 0; k < 40; ++k) {
        const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
        if (line(a, ab) > line(b, ab))
            hi = b;
        else
            lo = a;
    }
    const double f = 0.5 * (lo + hi);
    line(f, ab);
    const double amp = ab.norm();
    double res2 = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
        const double ph = 2.0 * std::numbers::pi * f * static_cast<double>(i) * dt_s;
        const double e = d(i) - ab(0) * std::cos(ph) - ab(1) * std::sin(ph);
        res2 += e * e;
    }
    const double sigma = std::sqrt(res2 / static_cast<double>(n - 4));
    out.amplitude = amp;
    out.noise_sd = sigma;
    std::nth_element(powers.begin(), powers.begin() + static_cast<long>(powers.size() / 2),
                     powers.end());
    const double median = powers[powers.size() / 2];
    if (best_p < 25.0 * median || amp < 2.0 * sigma / std::sqrt(static_cast<double>(n))) {
        out.hz = Estimate::refuse("no ripple stands out of the noise between " +
                                  std::to_string(static_cast<int>(min_hz)) + " and " +
                                  std::to_string(static_cast<int>(max_hz)) + " Hz");
        return out;
    }
    // Cramer-Rao bound of a sinusoid's frequency in white noise.
    const double N = static_cast<double>(n);
    const double var = 12.0 * sigma * sigma /
                       (std::pow(2.0 * std::numbers::pi * dt_s, 2) * amp * amp * N * (N * N - 1.0));
    out.hz = {f, std::sqrt(var), {}};
    return out;
}

double accumulator_lag_factor(double p_bar) {
    constexpr double kKappa = 1.4;  // the gas's polytropic exponent (8)
    const double p = std::max(0.01, p_bar);
    return p * std::pow(1.0 / (1.0 + p), 1.0 / kKappa) / (1.0 + p);
}

namespace {

// The model on the sample grid, the pressure at the transducer in bar: the valve's angle (a
// ramp of `slope` in sqrt(bar) for `T` from t0, seen `h` later) sets where the node would
// settle, s_ss; the node (sqrt(bar)) follows through the accumulator (8)-(10) against the
// outflow, the return's share at the node and the nozzles' share (13) at the far end of the
// hose's second-order section (6)-(7), which also gives the transducer its pressure. In flow
// balance (11) relative to the pump's mean flow q, with the nozzles' share s_y / a (a = alpha in
// sqrt(bar), the map's value at the closed valve):
//   ds/dt = s / tau(s^2) * (q - s / s_ss + (s - s_y) / a - relief(s^2))
// (with q = 1 and no relief: s / tau * ((s_ss - s) + s_ss (s - s_y) / a) / s_ss),
// tau(p) the accumulator's time constant 2 p C(p) / K_p, `tau` at the level before the pulse.
// a = 0 leaves the nozzles out (a node that sees the whole outflow at once). With a ripple, q is
// the pump's (12) at that frequency and the shaft's phase at t = 0 (the relief valve cracks on
// its peaks), and the node first runs at the level before until its ripple repeats; without,
// q = 1. RK4 at a quarter of the sample period.
struct PulseCircuit {
    double level = 0.0, slope = 0.0, t0 = 0.0, T = 0.0, h = 0.0, tau = 0.0;
    double hose_hz = 0.0, zeta = 0.0, a = 0.0, ripple_hz = 0.0, pump_phase_rad = 0.0;
    MapShape shape{};
};

// The ramp from `level` to `level + slope T`, a share f in [0, 1] of the way: straight in
// sqrt(bar), or straight in the angle through the map (20) where a shape is given and both ends
// are on its branch.
struct Ramp {
    double level = 0.0, slope = 0.0, T = 0.0;
    bool curved = false;
    double xb = 0.0, xa = 0.0;
    MapShape m{};
    Ramp(double level_, double slope_, double T_, const MapShape& shape)
        : level(level_), slope(slope_), T(T_), m(shape) {
        const double after = level + slope * T;
        auto angle = [&](double s) { return (m.a * m.x0 + s * m.g) / (m.a - s); };  // (20)^-1
        if (m.a > 0.0 && level < m.a && after < m.a && level > 0.0 && after > 0.0) {
            xb = angle(level);
            xa = angle(after);
            curved = xb + m.g > 0.5 && xa + m.g > 0.5;
        }
    }
    double at(double f) const {
        if (!curved) return level + slope * T * f;
        const double x = xb + (xa - xb) * f;
        return m.a * (x - m.x0) / (x + m.g);
    }
};

void simulate(std::vector<double>& out, double dt, const PulseCircuit& c) {
    const double w = 2.0 * std::numbers::pi * c.hose_hz;
    const double inv_a = c.a > 0.0 ? 1.0 / c.a : 0.0;
    const model::CheckValveParams relief;
    const Ramp ramp(c.level, c.slope, c.T, c.shape);
    auto target = [&](double t) {
        const double f = c.T > 0.0 ? std::clamp((t - c.t0 - c.h) / c.T, 0.0, 1.0) : 1.0;
        return std::max(0.1, ramp.at(f));
    };
    auto pump = [&](double t) {  // (12): |sin| at half the ripple's frequency
        const double arg = std::numbers::pi * c.ripple_hz * t + c.pump_phase_rad;
        return std::numbers::pi / 2.0 * std::abs(std::sin(arg));
    };
    double x = std::max(0.1, c.level), y = x * x, v = 0.0;  // node sqrt(bar), hose bar and rate
    const int sub = 4;
    const double hs = dt / sub;
    const double tau_ref = accumulator_lag_factor(x * x);
    auto f = [&](double t, double x_, double y_, double v_, double& dx, double& dy, double& dv) {
        const double s = std::max(0.1, x_), s_ss = target(t);
        const double s_y = std::sqrt(std::max(0.0, y_));
        const double tau_now = c.tau * accumulator_lag_factor(s * s) / tau_ref;
        if (c.ripple_hz > 0.0) {
            const double q_relief =
                std::max(0.0, s * s - relief.crack_bar) / relief.full_flow_overpressure_bar;
            dx = s / tau_now * (pump(t) - s / s_ss + (s - s_y) * inv_a - q_relief);
        } else {
            dx = s / tau_now * ((s_ss - s) + s_ss * (s - s_y) * inv_a) / s_ss;
        }
        dy = v_;
        dv = w * w * (s * s - y_) - 2.0 * c.zeta * w * v_;
    };
    auto advance = [&](double t) {
        double a1, b1, c1, a2, b2, c2, a3, b3, c3, a4, b4, c4;
        f(t, x, y, v, a1, b1, c1);
        f(t + hs / 2, x + hs / 2 * a1, y + hs / 2 * b1, v + hs / 2 * c1, a2, b2, c2);
        f(t + hs / 2, x + hs / 2 * a2, y + hs / 2 * b2, v + hs / 2 * c2, a3, b3, c3);
        f(t + hs, x + hs * a3, y + hs * b3, v + hs * c3, a4, b4, c4);
        x += hs / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
        y += hs / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
        v += hs / 6 * (c1 + 2 * c2 + 2 * c3 + c4);
    };
    if (c.ripple_hz > 0.0) {
        // Until the ripple repeats: the node's mean moves with the lag, the hose with its own.
        const double period_s = 1.0 / c.ripple_hz;
        const double settle_s = 6.0 * std::max(c.tau, 1.0 / std::max(1.0, c.hose_hz));
        const long steps = static_cast<long>(std::ceil(settle_s / period_s) * period_s / hs);
        for (long k = 0; k < steps; ++k)
            advance(static_cast<double>(k - steps) * hs);
    }
    for (std::size_t i = 0; i < out.size(); ++i) {
        out[i] = y;
        for (int k = 0; k < sub; ++k)
            advance(static_cast<double>(i) * dt + k * hs);
    }
}

}  // namespace

PulseResponse fit_pulse_response(std::span<const double> s, double dt, std::size_t window,
                                 double t0, double T, double alpha_sqrt_bar,
                                 const PulseResponse* start, double ripple_hz,
                                 double pump_phase_rad, const MapShape& shape,
                                 const HoseSection& hose) {
    PulseResponse out;
    const std::size_t n = s.size();
    const auto i0 = static_cast<std::size_t>(std::max(0.0, t0 / dt));
    if (n < i0 + 50 || i0 < window) {
        out.delay_s = out.lag_s = out.level_after = out.level_before =
            Estimate::refuse("the record around the pulse is too short");
        return out;
    }
    const double before = s[i0];
    const double after = s[n - 1];
    if (std::abs(after - before) < 1e-4) {
        out.delay_s = out.lag_s = out.level_after = out.level_before =
            Estimate::refuse("the pressure did not move");
        return out;
    }
    // The first guess of the delay: where the move reaches a fifth of its size.
    std::size_t i20 = i0;
    while (i20 < n && std::abs(s[i20] - before) < 0.2 * std::abs(after - before))
        ++i20;
    const double h0 =
        std::clamp(static_cast<double>(i20 - i0) * dt - 0.5 * static_cast<double>(window) * dt -
                       0.06,
                   0.01, 0.5);
    const bool fixed_hose = hose.hz > 0.0;
    const Eigen::Index np = fixed_hose ? 4 : 6;
    std::vector<double> model(n);
    auto residuals = [&](const Eigen::VectorXd& th, Eigen::VectorXd& r) {
        const double hz = fixed_hose ? hose.hz : th(4), zeta = fixed_hose ? hose.damping : th(5);
        simulate(model, dt,
                 {th(0), th(1), t0, T, th(2), th(3), hz, zeta, alpha_sqrt_bar, ripple_hz,
                  pump_phase_rad, shape});
        const std::vector<double> f = moving_mean(model, window);  // as the data: sqrt of the mean
        r.resize(static_cast<Eigen::Index>(n - window));
        for (std::size_t i = window; i < n; ++i)
            r(static_cast<Eigen::Index>(i - window)) = std::sqrt(std::max(0.0, f[i])) - s[i];
    };
    Eigen::VectorXd init(6);
    init << before, (after - before) / T, h0, 0.07, 10.0, 0.6;
    if (start && start->level_after.ok())
        init << start->level_before.value,
            (start->level_after.value - start->level_before.value) / T, start->delay_s.value,
            start->lag_s.value, start->hose_hz, start->hose_damping;
    const Eigen::VectorXd th0 = init.head(np);
    Eigen::VectorXd step(6);
    step << 1e-5, std::max(1e-5, std::abs(th0(1)) * 1e-4), 1e-4, 1e-4, 1e-2, 1e-3;
    auto project = [fixed_hose](Eigen::VectorXd& th) {
        th(2) = std::clamp(th(2), 0.0, 1.0);
        th(3) = std::clamp(th(3), 0.002, 2.0);
        if (fixed_hose) return;
        th(4) = std::clamp(th(4), 2.0, 100.0);
        th(5) = std::clamp(th(5), 0.2, 2.0);
    };
    const NlsResult fit = gauss_newton(residuals, th0, step.head(np), project);
    out.rms = fit.rms;
    if (!fit.ok) {
        out.delay_s = out.lag_s = out.level_after = out.level_before = Estimate::refuse(fit.problem);
        return out;
    }
    const auto& c = fit.covariance;
    out.level_before = {fit.theta(0), std::sqrt(c(0, 0)), {}};
    const double end_level = fit.theta(0) + fit.theta(1) * T;
    out.level_after = {end_level, std::sqrt(c(0, 0) + T * T * c(1, 1) + 2.0 * T * c(0, 1)), {}};
    out.delay_s = {fit.theta(2), std::sqrt(c(2, 2)), {}};
    out.lag_s = {fit.theta(3), std::sqrt(c(3, 3)), {}};
    out.hose_hz = fixed_hose ? hose.hz : fit.theta(4);
    out.hose_damping = fixed_hose ? hose.damping : fit.theta(5);
    return out;
}

std::vector<double> pulse_model(std::size_t n, double dt, double level, double slope, double t0,
                                double T, double h, double tau, double hose_hz, double zeta,
                                double alpha_sqrt_bar, double ripple_hz, double pump_phase_rad) {
    std::vector<double> out(n);
    simulate(out, dt,
             {level, slope, t0, T, h, tau, hose_hz, zeta, alpha_sqrt_bar, ripple_hz, pump_phase_rad});
    return out;
}

}  // namespace sprayd::calibrate

#include "calibrate/identify.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "control/stability.hpp"

namespace sprayd::calibrate {

namespace {

constexpr double kSqrtPaPerSqrtBar = 316.22776601683796;  // sqrt(1e5)
constexpr double kPaperA = 10.0;                          // the attraction rate of section VIII

struct Observation {
    double s = 0.0;   // sqrt(bar), steady
    double sd = 0.0;
    int segment = 0;  // 0: before the angle reference, 1: after it
    std::size_t moves_upto = 0;  // positions sum the moves [segment start, moves_upto)
};

struct MoveFit {
    bool used = false;
    PulseResponse r;
};

Estimate weighted_mean(const std::vector<Estimate>& xs, const std::string& none) {
    double w = 0.0, m = 0.0;
    for (const auto& x : xs) {
        if (!x.ok() || !(x.sd > 0.0)) continue;
        const double wi = 1.0 / (x.sd * x.sd);
        w += wi;
        m += wi * x.value;
    }
    if (w == 0.0) return Estimate::refuse(none);
    m /= w;
    // The spread between pulses is usually larger than each fit's own sd: take the larger.
    double s2 = 0.0;
    int n = 0;
    for (const auto& x : xs)
        if (x.ok() && x.sd > 0.0) s2 += (x.value - m) * (x.value - m), ++n;
    const double spread = n > 1 ? std::sqrt(s2 / (n - 1) / n) : 0.0;
    return {m, std::max(std::sqrt(1.0 / w), spread), {}};
}

int dir_of(const Move& m) {
    return m.voltage_v > 0 ? 1 : -1;
}

// The steady level after move k: its response fit, or the mean of the end of its hold.
Estimate level_after(const std::vector<double>& s, std::size_t from, std::size_t to,
                     std::size_t window) {
    const std::size_t take = std::min<std::size_t>(to - from, 300);
    if (to <= from + window) return Estimate::refuse("no hold after the move");
    double m = 0.0, m2 = 0.0;
    for (std::size_t i = to - take; i < to; ++i)
        m += s[i], m2 += s[i] * s[i];
    m /= static_cast<double>(take);
    const double var = std::max(0.0, m2 / static_cast<double>(take) - m * m);
    const double eff = std::max(1.0, static_cast<double>(take) / static_cast<double>(window));
    return {m, std::sqrt(var / eff) + 1e-4, {}};
}

}  // namespace

Result identify(const Record& rec, const model::ReducedParams& design) {
    Result out;
    const std::size_t n = rec.samples;
    const double dt = rec.dt_s;
    out.duration_s = static_cast<double>(n) * dt;
    std::vector<double> p_bar(n);
    for (std::size_t i = 0; i < n; ++i)
        p_bar[i] = rec.pressure_pa[i] * 1e-5;

    // Ripple, from the first hold.
    if (rec.ripple_end > rec.ripple_start) {
        const RippleFit rf = fit_ripple(
            {p_bar.data() + rec.ripple_start, rec.ripple_end - rec.ripple_start}, dt, 10.0, 60.0);
        out.ripple_hz = rf.hz;
    } else {
        out.ripple_hz = Estimate::refuse("the record has no hold to see the ripple in");
    }

    const std::size_t W = std::max<std::size_t>(1, rec.window);
    const std::vector<double> f = moving_mean(p_bar, W);
    std::vector<double> s(n);
    for (std::size_t i = 0; i < n; ++i)
        s[i] = std::sqrt(std::max(0.0, f[i]));

    // Each move's response: the steady levels, the delay, the lag.
    const auto& moves = rec.moves;
    std::vector<MoveFit> fits(moves.size());
    for (std::size_t k = 0; k < moves.size(); ++k) {
        const Move& m = moves[k];
        if (!m.moved || m.kind == MoveKind::stop || m.kind == MoveKind::approach) continue;
        const std::size_t next = k + 1 < moves.size() ? moves[k + 1].start : n;
        if (m.start < 2 * W + 60 || next <= m.end) continue;
        const std::size_t from = m.start - W - 60;
        fits[k].r = fit_pulse_response({s.data() + from, next - from}, dt, W,
                                       static_cast<double>(m.start - from) * dt,
                                       static_cast<double>(m.end - m.start) * dt);
        fits[k].used = fits[k].r.level_after.ok();
    }

    // Delays per direction: only moves that follow a move the same way (after a reversal the
    // mount's slack is taken up first, docs/MODEL.md).
    std::vector<Estimate> delays[2], lags;
    double lag_p = 0.0;
    int prev_dir = 0;
    for (std::size_t k = 0; k < moves.size(); ++k) {
        const Move& m = moves[k];
        if (!m.moved) continue;
        const int d = dir_of(m);
        if (fits[k].used && m.kind == MoveKind::pulse) {
            if (d == prev_dir) delays[d > 0 ? 0 : 1].push_back(fits[k].r.delay_s);
            lags.push_back(fits[k].r.lag_s);
            const double a = fits[k].r.level_before.value, b = fits[k].r.level_after.value;
            lag_p += 0.5 * (a * a + b * b);
        }
        prev_dir = d;
    }
    out.delay_close_s = weighted_mean(delays[0], "no closing pulse followed another one");
    out.delay_open_s = weighted_mean(delays[1], "no opening pulse followed another one");
    out.lag_s = weighted_mean(lags, "no pulse response could be fitted");
    out.lag_at_bar = lags.empty() ? 0.0 : lag_p / static_cast<double>(lags.size());

    // The steady points, each at the position the moves before it reached.
    std::vector<Observation> obs;
    std::size_t stop_index = moves.size();
    for (std::size_t k = 0; k < moves.size(); ++k)
        if (moves[k].kind == MoveKind::stop) stop_index = k;
    const bool reference = rec.open_stop_done && stop_index + 1 < moves.size() &&
                           moves[stop_index + 1].kind == MoveKind::approach;
    bool first = true;
    for (std::size_t k = 0; k < moves.size(); ++k) {
        const Move& m = moves[k];
        const int seg = k > stop_index ? 1 : 0;
        if (k == stop_index) continue;
        if (m.kind == MoveKind::approach) {
            if (!reference) break;
            const std::size_t next = k + 1 < moves.size() ? moves[k + 1].start : n;
            const Estimate e = level_after(s, m.end, next, W);
            if (e.ok()) obs.push_back({e.value, e.sd, 1, k + 1});
            continue;
        }
        if (seg == 1 && !reference) break;
        if (!fits[k].used) continue;
        if (first && seg == 0) {
            obs.push_back({fits[k].r.level_before.value, fits[k].r.level_before.sd, 0, k});
            first = false;
        }
        obs.push_back({fits[k].r.level_after.value, fits[k].r.level_after.sd, seg, k + 1});
    }

    const double a_d = design.alpha / kSqrtPaPerSqrtBar;
    const double x_zero = -design.beta / design.alpha;  // where the return opens: the geometry
    const double c1c = 0.5 * (rec.c1_bracket_close[0] + rec.c1_bracket_close[1]);
    const double c1o = 0.5 * (rec.c1_bracket_open[0] + rec.c1_bracket_open[1]);
    // theta: x0, a, gamma, K_open, c0_close, c0_open [, K_close]
    const int np = reference ? 7 : 6;
    auto position = [&](const Eigen::VectorXd& th, const Observation& o) {
        const double kc = reference ? th(6) : design.km_deg_per_vs;
        double x = o.segment == 0 ? th(0) : 0.0;  // segment 1 starts at the end stop (0 deg)
        const std::size_t begin = o.segment == 0 ? 0 : stop_index + 1;
        for (std::size_t k = begin; k < o.moves_upto; ++k) {
            const Move& m = moves[k];
            if (m.kind == MoveKind::stop) continue;
            if (!m.moved && m.kind != MoveKind::approach) continue;
            const int d = dir_of(m);
            const double km = d > 0 ? kc : th(3);
            const double c0 = d > 0 ? th(4) : th(5);
            const double drive = std::max(0.0, std::abs(m.voltage_v) - c0);
            x += d * km * drive * static_cast<double>(m.end - m.start) * dt;  // (16)
        }
        return x;
    };
    auto residuals = [&](const Eigen::VectorXd& th, Eigen::VectorXd& r) {
        r.resize(static_cast<Eigen::Index>(obs.size()));
        for (std::size_t j = 0; j < obs.size(); ++j) {
            const double x = position(th, obs[j]);
            const double den = x + th(2);
            const double model = den > 0.5 ? th(1) * (x - x_zero) / den : 1e3;  // (20)
            r(static_cast<Eigen::Index>(j)) = (model - obs[j].s) / std::max(obs[j].sd, 2e-3);
        }
    };
    Eigen::VectorXd th0(np), step(np);
    const double s0 = obs.empty() ? 1.4 : obs.front().s;
    const double b_d = design.beta / kSqrtPaPerSqrtBar;
    th0(0) = (b_d - design.gamma_deg * s0) / (s0 - a_d);
    th0(1) = a_d;
    th0(2) = design.gamma_deg;
    th0(3) = design.km_deg_per_vs;
    th0(4) = 0.9 * c1c;
    th0(5) = 0.9 * c1o;
    if (reference) th0(6) = design.km_deg_per_vs;
    step.head(6) << 1e-4, 1e-5, 1e-4, 1e-5, 1e-5, 1e-5;  // the seventh, with the reference, below
    if (reference) step(6) = 1e-5;
    const NlsResult fit = gauss_newton(residuals, th0, step.head(np), [&](Eigen::VectorXd& th) {
        th(3) = std::max(th(3), 1e-3);
        th(4) = std::clamp(th(4), 0.0, c1c + 0.5);
        th(5) = std::clamp(th(5), 0.0, c1o + 0.5);
        if (reference) th(6) = std::max(th(6), 1e-3);
    }, 200);
    auto est = [&](int j) -> Estimate {
        return {fit.theta(j), std::sqrt(std::max(0.0, fit.covariance(j, j))), {}};
    };
    out.angle_reference = reference;
    if (!fit.ok) {
        const std::string why = "the steady points could not be fitted: " + fit.problem;
        out.km_open = out.km_close = out.c0_open = out.c0_close = out.alpha = out.beta =
            out.gamma = Estimate::refuse(why);
    } else {
        out.km_open = est(3);
        out.km_close = reference ? est(6)
                                 : Estimate{design.km_deg_per_vs, 0.0, {}};
        out.c0_close = est(4);
        out.c0_open = est(5);
        const Estimate a = est(1);
        out.alpha = {a.value * kSqrtPaPerSqrtBar, a.sd * kSqrtPaPerSqrtBar, {}};
        out.beta = {-a.value * x_zero * kSqrtPaPerSqrtBar, a.sd * x_zero * kSqrtPaPerSqrtBar, {}};
        out.gamma = est(2);
        if (!reference)
            out.notes.push_back(
                "no angle reference: K_m, beta and gamma are relative to [design]'s K_m "
                "(the controllers behave the same; the numbers are not the valve's own)");
    }

    // Breakaway: the bisection's bracket, widened down to c0 where a move just above the
    // lower end would have been too small to see.
    auto breakaway = [&](const double* br, const Estimate& c0, const Estimate& km,
                         int dir) -> Estimate {
        if (br[1] <= 0.0) return Estimate::refuse("the breakaway probes did not run");
        double lo = br[0];
        if (c0.ok() && km.ok() && fit.ok) {
            // The pressure the probe at `lo` would have moved, had the valve broken away there.
            for (auto it = moves.rbegin(); it != moves.rend(); ++it) {
                const Move& m = *it;
                if (m.kind != MoveKind::probe || dir_of(m) != dir || std::abs(m.voltage_v) != lo)
                    continue;
                const double sp = s[m.start], a = fit.theta(1), g = fit.theta(2);
                const double x = (a * x_zero + sp * g) / (a - sp);  // (20) inverted
                const double slope_bar_per_deg = 2.0 * sp * a * (g + x_zero) / ((x + g) * (x + g));
                const double seen = std::abs(slope_bar_per_deg) * km.value *
                                    std::max(0.0, lo - c0.value) *
                                    static_cast<double>(m.end - m.start) * dt;
                if (seen < rec.threshold_bar) lo = std::max(std::min(lo, c0.value), 0.0);
                break;
            }
        }
        const double hi = br[1];
        return {0.5 * (lo + hi), (hi - lo) / std::sqrt(12.0), {}};
    };
    out.c1_close = breakaway(rec.c1_bracket_close, out.c0_close, out.km_close, 1);
    out.c1_open = breakaway(rec.c1_bracket_open, out.c0_open, out.km_open, -1);

    // Theorem 2 for the larger delay, and the tuned paper-smc gains (E h_max = 1/e).
    if (out.delay_open_s.ok() || out.delay_close_s.ok()) {
        double h = 0.0;
        for (const Estimate* e : {&out.delay_open_s, &out.delay_close_s})
            if (e->ok()) h = std::max(h, e->value + 2.0 * e->sd);
        out.e_max = control::e_max_theorem2(h);
        out.suggested = {control::fastest_decay_gain(h), kPaperA, h};
    }
    return out;
}

model::ReducedParams design_from(const Result& r, const model::ReducedParams& design) {
    model::ReducedParams d = design;
    auto mean2 = [](const Estimate& a, const Estimate& b, double keep) {
        if (a.ok() && b.ok()) return 0.5 * (a.value + b.value);
        if (a.ok()) return a.value;
        if (b.ok()) return b.value;
        return keep;
    };
    d.km_deg_per_vs = mean2(r.km_open, r.km_close, d.km_deg_per_vs);
    d.c0_v = mean2(r.c0_open, r.c0_close, d.c0_v);
    d.c1_v = std::max(d.c0_v, mean2(r.c1_open, r.c1_close, d.c1_v));
    if (r.alpha.ok() && r.beta.ok() && r.gamma.ok()) {
        d.alpha = r.alpha.value;
        d.beta = r.beta.value;
        d.gamma_deg = r.gamma.value;
    }
    if (r.delay_close_s.ok()) d.delay_closing_s = r.delay_close_s.value;
    if (r.delay_open_s.ok()) d.delay_opening_s = r.delay_open_s.value;
    return d;
}

Result truth_of(const model::PlantParams& plant, double at_bar) {
    const model::ReducedParams red = model::reduce(plant, plant.nozzle.count);
    Result t;
    auto exact = [](double v) { return Estimate{v, 0.0, {}}; };
    t.km_open = t.km_close = exact(red.km_deg_per_vs);
    t.c0_open = t.c0_close = exact(red.c0_v);
    t.c1_open = t.c1_close = exact(red.c1_v);
    t.delay_open_s = exact(plant.valve.delay_opening_s);
    t.delay_close_s = exact(plant.valve.delay_closing_s);
    t.alpha = exact(red.alpha);
    t.beta = exact(red.beta);
    t.gamma = exact(red.gamma_deg);
    t.ripple_hz = exact(2.0 * plant.pump.speed_rpm / 60.0);  // two pistons: twice the shaft
    // The accumulator's time constant at `at_bar` (docs/MODEL.md): its capacitance against the
    // outflow's conductance K_p / (2 p). The hose is a separate section of the fitted model.
    const double p = at_bar * 1e5, kappa = plant.accumulator.kappa;
    const double v = plant.accumulator.gas_volume_l * 1e-3 *
                     std::pow(model::kAtmospherePa / (model::kAtmospherePa + p), 1.0 / kappa);
    const double cap = v / (kappa * (model::kAtmospherePa + p));
    const double kp = plant.pump.mean_flow_lpm * model::kM3sPerLpm;
    t.lag_s = exact(cap * 2.0 * p / kp);
    t.lag_at_bar = at_bar;
    t.angle_reference = true;
    return t;
}

}  // namespace sprayd::calibrate

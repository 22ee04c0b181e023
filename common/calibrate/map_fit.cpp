#include "calibrate/map_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace sprayd::calibrate {

namespace {

constexpr double kSqrtPaPerSqrtBar = 316.22776601683796;  // sqrt(1e5)
constexpr double kStartScales[] = {1.0, 0.5, 2.0};        // K_m starts: the population's range

int dir_of(const Move& m) {
    return m.voltage_v > 0 ? 1 : -1;
}

// The motor's time constants: electrical L/R, and mechanical I/(C + Bl^2/R), which is
// (I R / Bl) K_m: it grows with K_m. Those of the motor the model describes (docs/MODEL.md).
struct MotorLag {
    double electrical_s = 0.0, per_km = 0.0;  // per_km: seconds per deg/(V s)
    MotorLag() {
        const model::MotorParams m;
        const double R = m.resistance_ohm, Bl = m.torque_constant_nm_per_a;
        electrical_s = m.inductance_h / R;
        const double km_deg =
            Bl / (R * m.viscous_nm_s_per_rad + Bl * Bl) * 180.0 / std::numbers::pi;
        per_km = m.inertia_kg_m2 / (m.viscous_nm_s_per_rad + Bl * Bl / R) / km_deg;
    }
};

// How far a pulse of u for T turns the valve, per K_m: (16) with the motor's lags, within 2 %
// of the evaluation model's on a 20 ms pulse. The ball waits until the current reaches the
// breakaway's, c1/R (the electrical lag); what it loses speeding up it gets back coasting, except
// that the coast ends early: Coulomb friction brakes it towards -c0 K_m and it sticks at rest.
double drive_vs(double u, double c0, double c1, double T, double electrical_s, double tau_s) {
    const double run = u - c0;
    if (run <= 0.0) return 0.0;
    const double wait_s = u > c1 ? electrical_s * std::log(u / (u - c1)) : 0.0;
    const double t = std::max(0.0, T - wait_s);
    if (c0 <= 1e-6 || tau_s <= 0.0) return run * t;
    return run * t - c0 * tau_s * std::log1p(run * (1.0 - std::exp(-t / tau_s)) / c0);
}

// The breakaway voltage of one direction as the fit carries it. The ball waits for the current
// to reach c1/R, `L/R ln(u / (u - c1))` (drive_vs): on a sticky valve a probe just above c1 waits
// several times longer than one a tenth of a volt above, and with c1 taken at the middle of the
// bisection's bracket the fit gave that probe a travel up to 4 % too long and carried it into
// c0 (+7 % on a valve whose breakaway is twice its running friction, docs/BENCHMARKS.md). So c1
// is an unknown of the fit, as `z = ln(hi - c1)` below the bracket's top `hi` (the lowest
// voltage that broke away; the wait at hi is then linear in z), between the bracket's ends,
// with the bracket itself as a prior (its middle, sd width / sqrt(12)) so that a record with no
// probe near c1 leaves it there.
struct Breakaway {
    bool fitted = false;
    double lo = 0.0, hi = 0.0;  // the bracket, V
    double fixed = 0.0;         // c1 when not fitted
    double c1(double z) const { return fitted ? hi - std::exp(z) : fixed; }
    double z_lo() const { return std::log(1e-6); }
    double z_hi() const { return std::log(hi - lo); }
    double z_mid() const { return std::log(0.5 * (hi - lo)); }
    double prior_sd() const { return (hi - lo) / std::sqrt(12.0); }
};

Breakaway breakaway_of(const double* bracket) {
    Breakaway b;
    b.lo = bracket[0];
    b.hi = bracket[1];
    b.fixed = 0.5 * (b.lo + b.hi);
    b.fitted = b.hi > 0.0 && b.hi - b.lo > 1e-3;
    return b;
}

struct Problem {
    const Record& rec;
    const std::vector<SteadyPoint>& points;
    bool reference;
    std::size_t stop_index;
    double km_design, x_zero;
    Breakaway close, open;
    int c1_index;  // th(c1_index), th(c1_index + 1): z of the closing and opening breakaway
    MotorLag lag{};

    double c1_of(const Eigen::VectorXd& th, int d) const {
        return d > 0 ? close.c1(th(c1_index)) : open.c1(th(c1_index + 1));
    }

    // The angle the moves before point o reached: (16), each move K_m (u - c0) T.
    double position(const Eigen::VectorXd& th, const SteadyPoint& o) const {
        const double kc = reference ? th(6) : km_design;
        double x = o.segment == 0 ? th(0) : 0.0;  // segment 1 starts at the end stop (0 deg)
        const std::size_t begin = o.segment == 0 ? 0 : stop_index + 1;
        const double c1s[2] = {c1_of(th, 1), c1_of(th, -1)};
        for (std::size_t k = begin; k < o.moves_upto; ++k) {
            const Move& m = rec.moves[k];
            if (m.kind == MoveKind::stop) continue;
            if (!m.moved && m.kind != MoveKind::approach) continue;
            const int d = dir_of(m);
            const double km = d > 0 ? kc : th(3);
            const double c0 = d > 0 ? th(4) : th(5);
            const double T = static_cast<double>(m.end - m.start) * rec.dt_s;
            const double c1 = std::max(c0, c1s[d > 0 ? 0 : 1]);
            x += d * km *
                 drive_vs(std::abs(m.voltage_v), c0, c1, T, lag.electrical_s,
                          lag.per_km * km);  // (16)
        }
        return x;
    }

    void residuals(const Eigen::VectorXd& th, Eigen::VectorXd& r) const {
        r.resize(static_cast<Eigen::Index>(points.size()) + 2);
        for (std::size_t j = 0; j < points.size(); ++j) {
            const double x = position(th, points[j]);
            const double den = x + th(2);
            const double model =
                den > 0.5 ? th(1) * (x - x_zero) / den * points[j].ripple_ratio : 1e3;  // (20)
            r(static_cast<Eigen::Index>(j)) = (model - points[j].s) / std::max(points[j].sd, 2e-3);
        }
        // The brackets as priors of the two breakaway voltages; where one is not fitted its z
        // is held at 0 (project), and this row keeps the fit determined in it.
        const auto n = static_cast<Eigen::Index>(points.size());
        for (const int j : {0, 1}) {
            const Breakaway& b = j == 0 ? close : open;
            const double z = th(c1_index + j);
            r(n + j) = b.fitted ? (b.c1(z) - b.fixed) / b.prior_sd() : z;
        }
    }
};

}  // namespace

MapFit fit_map(const Record& rec, const std::vector<SteadyPoint>& points, bool reference,
               std::size_t stop_index, const model::ReducedParams& design) {
    MapFit out;
    out.reference = reference;
    out.x_zero_deg = -design.beta / design.alpha;  // where the return opens: the geometry
    const int nb = reference ? 7 : 6;               // the unknowns before the breakaways'
    const Problem problem{rec,
                          points,
                          reference,
                          stop_index,
                          design.km_deg_per_vs,
                          out.x_zero_deg,
                          breakaway_of(rec.c1_bracket_close),
                          breakaway_of(rec.c1_bracket_open),
                          nb};
    const int np = nb + 2;
    const double c1_close_v = problem.close.fixed, c1_open_v = problem.open.fixed;
    const double a_d = design.alpha / kSqrtPaPerSqrtBar;
    const double b_d = design.beta / kSqrtPaPerSqrtBar;
    const double s0 = points.empty() ? 1.4 : points.front().s;
    Eigen::VectorXd step(np);
    step.head(6) << 1e-4, 1e-5, 1e-4, 1e-5, 1e-5, 1e-5;
    if (reference) step(6) = 1e-5;
    step(nb) = step(nb + 1) = 1e-3;
    auto project = [&](Eigen::VectorXd& th) {
        th(3) = std::max(th(3), 1e-3);
        th(4) = std::clamp(th(4), 0.0, c1_close_v + 0.5);
        th(5) = std::clamp(th(5), 0.0, c1_open_v + 0.5);
        if (reference) th(6) = std::max(th(6), 1e-3);
        for (const int j : {0, 1}) {
            const Breakaway& b = j == 0 ? problem.close : problem.open;
            th(nb + j) = b.fitted ? std::clamp(th(nb + j), b.z_lo(), b.z_hi()) : 0.0;
        }
    };
    auto residuals = [&](const Eigen::VectorXd& th, Eigen::VectorXd& r) {
        problem.residuals(th, r);
    };
    // From [design]'s K_m and from half and twice it: the one fit carries K_m, c0, the map and
    // the first angle together, and a valve far from [design] can fall into another minimum.
    bool have = false;
    double best = 0.0;
    for (const double scale : kStartScales) {
        Eigen::VectorXd th0(np);
        th0(0) = (b_d - design.gamma_deg * s0) / (s0 - a_d);
        th0(1) = a_d;
        th0(2) = design.gamma_deg;
        th0(3) = scale * design.km_deg_per_vs;
        th0(4) = 0.9 * c1_close_v;
        th0(5) = 0.9 * c1_open_v;
        if (reference) th0(6) = scale * design.km_deg_per_vs;
        th0(nb) = problem.close.fitted ? problem.close.z_mid() : 0.0;
        th0(nb + 1) = problem.open.fitted ? problem.open.z_mid() : 0.0;
        NlsResult fit = gauss_newton(residuals, th0, step, project, 200);
        const double ssr = fit.rms * fit.rms;
        if (!have || (fit.ok && !out.fit.ok) || (fit.ok == out.fit.ok && ssr < best)) {
            out.fit = std::move(fit);
            best = ssr;
            have = true;
        }
    }
    // The wait is steep in c1 only close to the bracket's top, and a fit started in the middle
    // of the bracket can stay there although the probes say otherwise (seed 3 plant 6's opening
    // breakaway): each breakaway again from near the top, and from the middle, keeping the best.
    for (const int j : {0, 1}) {
        const Breakaway& b = j == 0 ? problem.close : problem.open;
        if (!b.fitted || !out.fit.ok) continue;
        for (const double z : {std::log(1e-3 * (b.hi - b.lo)), b.z_mid()}) {
            Eigen::VectorXd th0 = out.fit.theta;
            if (std::abs(th0(nb + j) - z) < 1.0) continue;
            th0(nb + j) = z;
            NlsResult fit = gauss_newton(residuals, th0, step, project, 200);
            const double ssr = fit.rms * fit.rms;
            if (fit.ok && ssr < best) {
                out.fit = std::move(fit);
                best = ssr;
            }
        }
    }
    for (const int j : {0, 1}) {
        const Breakaway& b = j == 0 ? problem.close : problem.open;
        out.c1_v[j] = b.c1(out.fit.theta.size() > nb + j ? out.fit.theta(nb + j) : 0.0);
    }
    // The residuals are the points' and the two priors'; best is their mean square.
    const auto rows = static_cast<double>(points.size() + 2);
    if (rows > np) out.chi2_per_dof = best * rows / (rows - np);
    return out;
}

}  // namespace sprayd::calibrate

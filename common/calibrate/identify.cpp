#include "calibrate/identify.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <future>
#include <numbers>
#include <thread>

#include "calibrate/map_fit.hpp"
#include "calibrate/ripple_mean.hpp"
#include "control/stability.hpp"

namespace sprayd::calibrate {

namespace {

constexpr double kSqrtPaPerSqrtBar = 316.22776601683796;  // sqrt(1e5)
constexpr double kPaperA = 10.0;                          // the attraction rate of section VIII
// The map fit's residuals are in units of each point's own sd: far above 1 per degree of
// freedom, the model (16), (20) does not explain the points (a wrong minimum, a valve that
// slipped) and its numbers are not presented as measured.
constexpr double kMapChi2Max = 400.0;

// The reduced model's own error, added to the fits' sds (add_model_allowance).
constexpr double kAllowanceValve = 0.003;    // K_m and c0, relative
constexpr double kAllowanceDelayS = 0.0015;  // the delays
constexpr double kAllowanceMap = 0.015;      // alpha, beta, gamma, relative
constexpr double kAllowanceLag = 0.06;       // the accumulator's lag, relative
// The pulses are fitted again with the measured alpha where it differs from [design]'s by more.
constexpr double kRefitAlpha = 0.01;
// ... and again with the pump's ripple carried through the node where the node's ripple is at
// least this share of the pressure (ripple_refit).
constexpr double kRefitRipple = 0.1;
// How far the pump's phase moves a pulse's steady-flow lag (-40 % to +18 % on a 0.24 L charge,
// docs/BENCHMARKS.md): the ripple's fit of a pulse may change it by these factors, no more.
constexpr double kRippleLagRatio[2] = {0.6, 2.0};
// A pulse's fit whose residuals are more than this many times the median pulse's is not used for
// the delays and the lag (delays_and_lag); nor is a lag this close to the fit's lower bound.
constexpr double kOutlierRms = 3.0;
constexpr double kLagFloorS = 0.0025;
// The pulse fits run on this many threads at most (fit_responses).
constexpr unsigned kMaxFitThreads = 8;

std::string format_chi2(double chi2) {
    char b[200];
    std::snprintf(b, sizeof b,
                  "the steady points do not fit (16) and (20): residuals %.0f times their noise; "
                  "run it again with the boom open and the pressure steady",
                  std::sqrt(chi2));
    return b;
}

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

// The upper median (reorders v; v not empty).
double median_of(std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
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

// The phase ripple: the pump's line in the first hold.
Estimate ripple_of(const Record& rec, const std::vector<double>& p_bar) {
    if (rec.ripple_end <= rec.ripple_start)
        return Estimate::refuse("the record has no hold to see the ripple in");
    return fit_ripple({p_bar.data() + rec.ripple_start, rec.ripple_end - rec.ripple_start},
                      rec.dt_s, 10.0, 60.0)
        .hz;
}

// Each pulse's and probe's response (fit.hpp): the levels before and after, the delay, the lag;
// `a` is (20)'s alpha in sqrt(bar), which gives the nozzles' share of the flow; `start` an
// earlier fit of the same moves to start from.
// With `ripple`, the pump's ripple is carried through the node, each pulse at the pump's phase
// read off the raw record before it (ripple_refit).
struct PulseRipple {
    RippleCircuit circuit;
    const std::vector<double>* p_bar = nullptr;
};

std::vector<MoveFit> fit_responses(const Record& rec, const std::vector<double>& s, std::size_t W,
                                   double a, const std::vector<MoveFit>* start = nullptr,
                                   const PulseRipple* ripple = nullptr,
                                   const MapShape& shape = {}, const HoseSection& hose = {}) {
    const auto& moves = rec.moves;
    const std::size_t n = rec.samples;
    std::vector<MoveFit> fits(moves.size());
    auto fit_one = [&](std::size_t k) {
        const Move& m = moves[k];
        if (!m.moved || m.kind == MoveKind::stop || m.kind == MoveKind::approach) return;
        const std::size_t next = k + 1 < moves.size() ? moves[k + 1].start : n;
        if (m.start < 2 * W + 60 || next <= m.end) return;
        const std::size_t from = m.start - W - 60;
        const PulseResponse* from_fit =
            start && (*start)[k].used ? &(*start)[k].r : nullptr;
        double hz = 0.0, phase = 0.0;
        if (ripple && from_fit) {
            hz = ripple->circuit.ripple_hz;
            phase = pump_phase_rad({ripple->p_bar->data() + from, m.start - from}, rec.dt_s,
                                   from_fit->level_before.value, ripple->circuit);
        }
        fits[k].r = fit_pulse_response({s.data() + from, next - from}, rec.dt_s, W,
                                       static_cast<double>(m.start - from) * rec.dt_s,
                                       static_cast<double>(m.end - m.start) * rec.dt_s, a,
                                       from_fit, hz, phase, shape, hose);
        fits[k].used = fits[k].r.level_after.ok();
    };
    // Each pulse's fit is its own (it reads the record and writes its own slot): they run on
    // every core, which takes the wait after the sequence down by as much (the fits are most of
    // it, 15-40 s of CPU a run). The result is the same as one after the other.
    std::atomic<std::size_t> next_k{0};
    auto work = [&] {
        for (std::size_t k; (k = next_k.fetch_add(1)) < moves.size();)
            fit_one(k);
    };
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::future<void>> others;
    for (unsigned w = 1; w < std::min(cores, kMaxFitThreads); ++w)
        others.push_back(std::async(std::launch::async, work));
    work();
    for (auto& f : others)
        f.get();
    return fits;
}

// The delays per direction, from pulses that follow a move the same way (after a reversal the
// mount's slack is taken up first, docs/MODEL.md), and the lag from every pulse.
void delays_and_lag(const Record& rec, const std::vector<MoveFit>& fits, Result& out) {
    std::vector<Estimate> delays[2], lags;
    std::vector<double> lag_p;  // the pressure each lag is at, bar
    // A pulse whose fit leaves residuals far above the others' found another minimum (seen: a
    // lag of 2.5 ms against the others' 64-79 ms at 60 times their residuals; with its small sd
    // it took the plant's lag 13 % short, and two such pulses another's 57 %): its delay and lag
    // are not what its record says. Nor is a lag on the fit's lower bound.
    std::vector<double> rms;
    for (std::size_t k = 0; k < rec.moves.size(); ++k)
        if (rec.moves[k].moved && fits[k].used && rec.moves[k].kind == MoveKind::pulse)
            rms.push_back(fits[k].r.rms);
    const double rms_max = rms.empty() ? 0.0 : kOutlierRms * median_of(rms);
    int prev_dir = 0;
    for (std::size_t k = 0; k < rec.moves.size(); ++k) {
        const Move& m = rec.moves[k];
        if (!m.moved) continue;
        const int d = dir_of(m);
        if (fits[k].used && m.kind == MoveKind::pulse && fits[k].r.rms <= rms_max &&
            fits[k].r.lag_s.value > kLagFloorS) {
            if (d == prev_dir) delays[d > 0 ? 0 : 1].push_back(fits[k].r.delay_s);
            lags.push_back(fits[k].r.lag_s);
            const double a = fits[k].r.level_before.value;
            lag_p.push_back(a * a);
        }
        prev_dir = d;
    }
    out.delay_close_s = weighted_mean(delays[0], "no closing pulse followed another one");
    out.delay_open_s = weighted_mean(delays[1], "no opening pulse followed another one");
    // Each pulse's lag at its own pressure, brought to their mean pressure (fit.hpp).
    double at = 0.0;
    for (const double p : lag_p)
        at += p / static_cast<double>(lag_p.size());
    for (std::size_t j = 0; j < lags.size(); ++j) {
        const double scale = accumulator_lag_factor(at) / accumulator_lag_factor(lag_p[j]);
        lags[j].value *= scale;
        lags[j].sd *= scale;
    }
    out.lag_s = weighted_mean(lags, "no pulse response could be fitted");
    out.lag_at_bar = at;
}

struct Steady {
    std::vector<SteadyPoint> points;
    std::size_t stop_index = 0;
    bool reference = false;
};

// The steady points, each at the angle the moves before it reached; the angle reference's
// points after the open end stop, if it ran to its end.
Steady steady_points(const Record& rec, const std::vector<MoveFit>& fits,
                     const std::vector<double>& s, std::size_t W) {
    const auto& moves = rec.moves;
    Steady out;
    out.stop_index = moves.size();
    for (std::size_t k = 0; k < moves.size(); ++k)
        if (moves[k].kind == MoveKind::stop) out.stop_index = k;
    const std::size_t stop = out.stop_index;
    out.reference =
        rec.open_stop_done && stop + 1 < moves.size() && moves[stop + 1].kind == MoveKind::approach;
    bool first = true;
    for (std::size_t k = 0; k < moves.size(); ++k) {
        const Move& m = moves[k];
        const int seg = k > stop ? 1 : 0;
        if (k == stop) continue;
        if (m.kind == MoveKind::approach) {
            if (!out.reference) break;
            // A pulsed approach: the steady point after its last pulse.
            if (k + 1 < moves.size() && moves[k + 1].kind == MoveKind::approach) continue;
            const std::size_t next = k + 1 < moves.size() ? moves[k + 1].start : rec.samples;
            const Estimate e = level_after(s, m.end, next, W);
            if (e.ok()) out.points.push_back({e.value, e.sd, 1, k + 1});
            continue;
        }
        if (seg == 1 && !out.reference) break;
        if (!fits[k].used) continue;
        if (first && seg == 0) {
            out.points.push_back({fits[k].r.level_before.value, fits[k].r.level_before.sd, 0, k});
            first = false;
        }
        out.points.push_back({fits[k].r.level_after.value, fits[k].r.level_after.sd, seg, k + 1});
    }
    return out;
}

// The trailing mean the fits see the record through: one period of the measured ripple, which
// takes out every harmonic of it (the sequence's own window, at least 60 ms, can be two periods,
// longer than a small accumulator's lag); the sequence's window where no ripple was measured.
std::size_t fit_window(const Record& rec, const Estimate& ripple_hz) {
    if (!ripple_hz.ok() || !(ripple_hz.value > 0.0)) return std::max<std::size_t>(1, rec.window);
    const auto period = static_cast<std::size_t>(std::lround(1.0 / (ripple_hz.value * rec.dt_s)));
    return std::clamp<std::size_t>(period, 1, std::max<std::size_t>(1, rec.window));
}

// The circuit the pump's ripple runs through, as measured: the ripple's frequency, the lag, the
// hose's section (the median of the pulses'), (20)'s alpha `a` in sqrt(bar).
RippleCircuit ripple_circuit(const Result& out, const std::vector<MoveFit>& fits, double a) {
    RippleCircuit c;
    if (!out.ripple_hz.ok() || !out.lag_s.ok()) return c;
    std::vector<double> hz, damping;
    for (const auto& f : fits)
        if (f.used) hz.push_back(f.r.hose_hz), damping.push_back(f.r.hose_damping);
    if (hz.empty()) return c;
    c.ripple_hz = out.ripple_hz.value;
    c.lag_s = out.lag_s.value;
    c.lag_at_bar = out.lag_at_bar;
    c.hose_hz = median_of(hz);
    c.hose_damping = median_of(damping);
    c.alpha_sqrt_bar = a;
    return c;
}

// The hose's section, the circuit's own: the median of the pulses' (the probes' moves are too
// small to tell it). Fitted with each pulse, on a noisy record it trades against the delay (a
// pulse read the hose at 12.8 Hz and damping 0.20, the others near 9 Hz and 0.45, and its delay
// 15 ms long, docs/BENCHMARKS.md): the pulses are fitted again with this one.
HoseSection hose_of(const Record& rec, const std::vector<MoveFit>& fits) {
    std::vector<double> hz, damping;
    for (std::size_t k = 0; k < fits.size(); ++k)
        if (fits[k].used && rec.moves[k].kind == MoveKind::pulse)
            hz.push_back(fits[k].r.hose_hz), damping.push_back(fits[k].r.hose_damping);
    if (hz.size() < 3) return {};
    return {median_of(hz), median_of(damping)};
}

// Each steady point's held mean against (20)'s level there (ripple_mean.hpp): found from the
// held level itself, then once more from the level (20) would have.
void set_ripple_ratios(const RippleCircuit& c, std::vector<SteadyPoint>& points) {
    for (auto& pt : points) {
        double r = ripple_mean_ratio(pt.s, c);
        r = ripple_mean_ratio(pt.s / r, c);
        pt.ripple_ratio = r;
    }
}

// The node's ripple against its pressure, from the base harmonic of (12) through the measured
// lag: (4/3) / sqrt(1 + (2 pi f tau)^2) (docs/CALIBRATE.md).
double node_ripple_share(const Result& out) {
    if (!out.ripple_hz.ok() || !out.lag_s.ok()) return 0.0;
    const double wt = 2.0 * std::numbers::pi * out.ripple_hz.value * out.lag_s.value;
    return 4.0 / 3.0 / std::sqrt(1.0 + wt * wt);
}

// On a small gas charge the node's ripple is a third of its pressure or more, and its mean
// answers a valve change through the orifices' square roots and C(p) at the pressure of that
// moment of the ripple: the steady-flow model's lag and delay depend on where in the ripple the
// valve moved. The delays and the lag are taken from the pulses fitted again with the ripple
// carried through the node at the pump's phase. Their levels are the pump's mean flow's, so the
// held means, the steady points and the lag's pressure stay the first fit's; each lag is
// brought from the one level to the other. A pulse whose second fit leaves larger residuals
// than its first, or moves its lag further than the phase can, keeps the first.
void ripple_refit(const Record& rec, const std::vector<double>& s,
                  const std::vector<double>& p_bar, std::size_t W, const RippleCircuit& c,
                  const std::vector<MoveFit>& fits, const MapShape& shape, bool fix_hose,
                  Result& out) {
    if (node_ripple_share(out) < kRefitRipple || !(c.ripple_hz > 0.0)) return;
    const PulseRipple ripple{c, &p_bar};
    std::vector<MoveFit> rf = fit_responses(rec, s, W, c.alpha_sqrt_bar, &fits, &ripple, shape);
    if (fix_hose) {
        // The hose as this model sees it (the steady-flow model's, on a small charge, is off by
        // 5-10 % and takes the lag with it), then every pulse again with it.
        const HoseSection hose = hose_of(rec, rf);
        if (hose.hz > 0.0) {
            std::vector<MoveFit> again =
                fit_responses(rec, s, W, c.alpha_sqrt_bar, &fits, &ripple, shape, hose);
            for (std::size_t k = 0; k < rf.size(); ++k)
                if (again[k].used) rf[k] = again[k];
        }
    }
    for (std::size_t k = 0; k < rf.size(); ++k) {
        // A pulse the ripple's model does not explain better, or whose lag it takes out of
        // the range the phase can move it by (a phase misread, another minimum), keeps its
        // first fit.
        const double ratio = rf[k].r.lag_s.value / fits[k].r.lag_s.value;
        if (!rf[k].used || !fits[k].used || !(rf[k].r.rms <= fits[k].r.rms) ||
            !(ratio >= kRippleLagRatio[0] && ratio <= kRippleLagRatio[1])) {
            rf[k] = fits[k];
            continue;
        }
        const double held = fits[k].r.level_before.value, mean_flow = rf[k].r.level_before.value;
        const double scale =
            accumulator_lag_factor(held * held) / accumulator_lag_factor(mean_flow * mean_flow);
        rf[k].r.lag_s.value *= scale;
        rf[k].r.lag_s.sd *= scale;
        rf[k].r.level_before = fits[k].r.level_before;
        rf[k].r.level_after = fits[k].r.level_after;
    }
    delays_and_lag(rec, rf, out);
}

// K_m, c0, alpha, beta, gamma from the map fit, or the reason it could not tell them.
void map_estimates(const MapFit& map, const model::ReducedParams& design, Result& out) {
    const NlsResult& fit = map.fit;
    auto est = [&](int j) -> Estimate {
        return {fit.theta(j), std::sqrt(std::max(0.0, fit.covariance(j, j))), {}};
    };
    out.angle_reference = map.reference;
    std::string why;
    if (!fit.ok)
        why = "the steady points could not be fitted: " + fit.problem;
    else if (map.chi2_per_dof > kMapChi2Max)
        why = format_chi2(map.chi2_per_dof);
    if (!why.empty()) {
        out.km_open = out.km_close = out.c0_open = out.c0_close = out.alpha = out.beta = out.gamma =
            Estimate::refuse(why);
        return;
    }
    out.km_open = est(3);
    out.km_close = map.reference ? est(6) : Estimate{design.km_deg_per_vs, 0.0, {}};
    out.c0_close = est(4);
    out.c0_open = est(5);
    const Estimate a = est(1);
    const double x_zero = map.x_zero_deg;
    out.alpha = {a.value * kSqrtPaPerSqrtBar, a.sd * kSqrtPaPerSqrtBar, {}};
    out.beta = {
        -a.value * x_zero * kSqrtPaPerSqrtBar, a.sd * std::abs(x_zero) * kSqrtPaPerSqrtBar, {}};
    out.gamma = est(2);
    if (!map.reference)
        out.notes.push_back(
            "no angle reference: K_m, beta and gamma are relative to [design]'s K_m "
            "(the controllers behave the same; the numbers are not the valve's own)");
}

// Breakaway: the bisection's bracket, widened down to c0 where a move just above the lower end
// would have been too small to see.
Estimate breakaway(const Record& rec, const std::vector<double>& s, const MapFit& map,
                   const double* br, const Estimate& c0, const Estimate& km, int dir) {
    if (br[1] <= 0.0) return Estimate::refuse("the breakaway probes did not run");
    double lo = br[0];
    if (c0.ok() && km.ok() && map.fit.ok) {
        const double x_zero = map.x_zero_deg;
        // The pressure the probe at `lo` would have moved, had the valve broken away there.
        for (auto it = rec.moves.rbegin(); it != rec.moves.rend(); ++it) {
            const Move& m = *it;
            if (m.kind != MoveKind::probe || dir_of(m) != dir || std::abs(m.voltage_v) != lo)
                continue;
            const double sp = s[m.start], a = map.fit.theta(1), g = map.fit.theta(2);
            const double x = (a * x_zero + sp * g) / (a - sp);  // (20) inverted
            const double slope_bar_per_deg = 2.0 * sp * a * (g + x_zero) / ((x + g) * (x + g));
            const double seen = std::abs(slope_bar_per_deg) * km.value *
                                std::max(0.0, lo - c0.value) *
                                static_cast<double>(m.end - m.start) * rec.dt_s;
            if (seen < rec.threshold_bar) lo = std::max(std::min(lo, c0.value), 0.0);
            break;
        }
    }
    const double hi = br[1];
    // The map fit carries c1 too (map_fit.cpp, Breakaway), for the probes' travel; its sd is
    // the record's alone, and on the population's sticky valves its value missed by up to 1.5 %
    // at 4 of those sds: the bracket is what is known.
    return {0.5 * (lo + hi), (hi - lo) / std::sqrt(12.0), {}};
}

// The fits' sds cover the noise of the record, not the reduced model's own error against the
// circuit (16)-(20): that is added to each, as measured on the population's plants
// (docs/BENCHMARKS.md, Calibration), so that two sds are a fair margin.
void add_model_allowance(Result& out) {
    auto widen = [](Estimate& e, double relative, double absolute) {
        if (!e.ok()) return;
        e.sd = std::hypot(e.sd, relative * std::abs(e.value), absolute);
    };
    for (Estimate* e : {&out.km_open, &out.km_close, &out.c0_open, &out.c0_close})
        widen(*e, kAllowanceValve, 0.0);
    for (Estimate* e : {&out.delay_open_s, &out.delay_close_s})
        widen(*e, 0.0, kAllowanceDelayS);
    for (Estimate* e : {&out.alpha, &out.beta, &out.gamma})
        widen(*e, kAllowanceMap, 0.0);
    widen(out.lag_s, kAllowanceLag, 0.0);
}

// Theorem 2 for the larger delay, and the tuned paper-smc gains (E h_max = 1/e).
void suggest(Result& out) {
    if (!out.delay_open_s.ok() && !out.delay_close_s.ok()) return;
    double h = 0.0;
    for (const Estimate* e : {&out.delay_open_s, &out.delay_close_s})
        if (e->ok()) h = std::max(h, e->value + 2.0 * e->sd);
    out.e_max = control::e_max_theorem2(h);
    out.suggested = {control::fastest_decay_gain(h), kPaperA, h};
}

}  // namespace

Result identify(const Record& rec, const model::ReducedParams& design) {
    Result out;
    const std::size_t n = rec.samples;
    out.duration_s = static_cast<double>(n) * rec.dt_s;
    std::vector<double> p_bar(n);
    for (std::size_t i = 0; i < n; ++i)
        p_bar[i] = rec.pressure_pa[i] * 1e-5;
    out.ripple_hz = ripple_of(rec, p_bar);

    const std::size_t W = fit_window(rec, out.ripple_hz);
    const std::vector<double> f = moving_mean(p_bar, W);
    std::vector<double> s(n);
    for (std::size_t i = 0; i < n; ++i)
        s[i] = std::sqrt(std::max(0.0, f[i]));

    // The nozzles' share of the flow, which reaches the node through the hose, needs (20)'s
    // alpha: [design]'s first, the measured one once the map is fitted.
    const double design_a = design.alpha / kSqrtPaPerSqrtBar;
    const std::vector<MoveFit> fits = fit_responses(rec, s, W, design_a);
    delays_and_lag(rec, fits, out);
    Steady steady = steady_points(rec, fits, s, W);
    set_ripple_ratios(ripple_circuit(out, fits, design_a), steady.points);
    MapFit map =
        fit_map(rec, steady.points, steady.reference, steady.stop_index, design);
    if (map.fit.ok) {
        // Again with what the map measured: the ramp's shape through (20) (a long pulse across
        // its curved part read the delay 25 ms long with a straight ramp, docs/BENCHMARKS.md),
        // the measured alpha for the nozzles' share where it differs from [design]'s, then the
        // ripple's.
        const bool new_alpha = std::abs(map.fit.theta(1) / design_a - 1.0) > kRefitAlpha;
        const double a = new_alpha ? map.fit.theta(1) : design_a;
        const MapShape shape{map.fit.theta(1), map.x_zero_deg, map.fit.theta(2)};
        const HoseSection hose = hose_of(rec, fits);
        const std::vector<MoveFit> refit =
            fit_responses(rec, s, W, a, &fits, nullptr, shape, hose);
        delays_and_lag(rec, refit, out);
        const RippleCircuit c = ripple_circuit(out, refit, a);
        if (new_alpha) {
            set_ripple_ratios(c, steady.points);
            map = fit_map(rec, steady.points, steady.reference, steady.stop_index, design);
        }
        ripple_refit(rec, s, p_bar, W, c, refit, shape, hose.hz > 0.0, out);
    } else {
        ripple_refit(rec, s, p_bar, W, ripple_circuit(out, fits, design_a), fits, {}, false, out);
    }
    map_estimates(map, design, out);
    out.c1_close = breakaway(rec, s, map, rec.c1_bracket_close, out.c0_close, out.km_close, 1);
    out.c1_open = breakaway(rec, s, map, rec.c1_bracket_open, out.c0_open, out.km_open, -1);
    add_model_allowance(out);
    suggest(out);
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

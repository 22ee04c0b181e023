#include "calibrate/sequence.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::calibrate {

namespace {
constexpr std::size_t kMaxMoves = 512;
constexpr double kStopLowBar = 0.3;  // the pressure is gone: the valve is past the map's zero
constexpr double kBarPerPa = 1e-5;
constexpr double kSettleS = 1.0;  // after the boom opens, before the ripple hold
constexpr double kFineMoveBar = 0.3;  // the largest move a fine breakaway probe may make
// A transducer noisier than this per sample (four times the one of docs/MODEL.md) gets a second
// sweep of the map, to the end of the range and back: (20)'s alpha is told by the map's points,
// and with one sweep a plant at 0.0093 bar read it 7.7 %, 2.5 % and 6.0 % high on three draws
// of the noise, 2.0 %, 1.0 % and 1.6 % with the second (docs/BENCHMARKS.md). The second sweep
// only starts early enough in the run (kSecondSweepBefore of max_s) that the phases after the
// map still fit.
constexpr double kNoisySensorBar = 0.008;
constexpr double kSecondSweepBefore = 0.45;

// The transducer's noise per sample: the third differences of the raw record, which leave white
// noise 20 times its variance and take the pump's ripple, smooth at the sample rate, nearly out
// ((2 pi f dt)^3, 0.7 % of its amplitude at 30 Hz).
double sensor_noise_bar(const double* p_pa, std::size_t n) {
    if (n < 10) return 0.0;
    double s2 = 0.0;
    for (std::size_t j = 3; j < n; ++j) {
        const double d = p_pa[j] - 3.0 * p_pa[j - 1] + 3.0 * p_pa[j - 2] - p_pa[j - 3];
        s2 += d * d;
    }
    return std::sqrt(s2 / (20.0 * static_cast<double>(n - 3))) * 1e-5;
}
constexpr double kSettleLookS = 0.3;  // a probe starts once the pressure moved less than ...
constexpr int kSettleMaxWaits = 10;   // ... a quarter of the threshold over this, or 3 s passed
constexpr double kProbeMoveBar = 0.25;  // the most a coarse breakaway probe should move
constexpr double kRoomShare = 0.5;      // a drive may take at most this share of the room left
constexpr double kShortestProbeS = 0.005;
constexpr double kApproachPeriodS = 0.15;  // a pulsed approach: a pulse at least every ...
constexpr double kApproachPulseS = 0.04;   // ... of at least this (the pulses' own lags)
int side(int dir) {
    return dir > 0 ? 0 : 1;
}
}  // namespace

std::string_view phase_name(Phase p) {
    switch (p) {
        case Phase::idle:
            return "idle";
        case Phase::ripple:
            return "ripple";
        case Phase::breakaway_close:
            return "breakaway_close";
        case Phase::breakaway_open:
            return "breakaway_open";
        case Phase::speed:
            return "speed";
        case Phase::map:
            return "map";
        case Phase::breakaway_fine_close:
            return "breakaway_fine_close";
        case Phase::breakaway_fine_open:
            return "breakaway_fine_open";
        case Phase::open_stop:
            return "open_stop";
        case Phase::approach:
            return "approach";
        case Phase::back:
            return "back";
        case Phase::done:
            return "done";
    }
    return "idle";
}

std::string_view phase_measuring(Phase p) {
    switch (p) {
        case Phase::idle:
            return "nothing";
        case Phase::ripple:
            return "valve held: the pump's ripple and the transducer's noise";
        case Phase::breakaway_close:
            return "short closing pulses: the voltage that starts the valve (c1 closing)";
        case Phase::breakaway_open:
            return "short opening pulses: the voltage that starts the valve (c1 opening)";
        case Phase::speed:
            return "pulses at two voltages each way: K_m and c0, the delays, the hydraulic lag";
        case Phase::map:
            return "steps over the pressure range: the static map alpha, beta, gamma (20)";
        case Phase::breakaway_fine_close:
            return "closing probes just above c0, long enough to show: c1 closing, finely";
        case Phase::breakaway_fine_open:
            return "opening probes just above c0, long enough to show: c1 opening, finely";
        case Phase::open_stop:
            return "valve driven fully open onto its end stop: the angle reference";
        case Phase::approach:
            return "closing from the end stop until the pressure comes: the angle reference";
        case Phase::back:
            return "closing steps back into the pressure range";
        case Phase::done:
            return "finished";
    }
    return "";
}

std::string_view run_state_name(RunState s) {
    switch (s) {
        case RunState::idle:
            return "idle";
        case RunState::running:
            return "running";
        case RunState::done:
            return "done";
        case RunState::aborted:
            return "aborted";
    }
    return "idle";
}

std::string_view abort_text(AbortReason r) {
    switch (r) {
        case AbortReason::none:
            return "";
        case AbortReason::operator_request:
            return "aborted by the operator";
        case AbortReason::write_request:
            return "aborted: another write request arrived (only calibrate may drive the valve "
                   "during a calibration)";
        case AbortReason::mode_change:
            return "aborted: the mode was changed";
        case AbortReason::pressure_signal:
            return "aborted: the pressure signal was lost or implausible, or the supervisor "
                   "took the valve (see the alarms)";
        case AbortReason::over_limit:
            return "aborted: the pressure went above [calibrate] max_bar; check the valve's "
                   "wiring (closing must raise the pressure) or lower step_bar";
        case AbortReason::under_limit:
            return "aborted: the pressure went below [calibrate] min_bar; check the valve's "
                   "wiring (opening must lower the pressure) or lower step_bar";
        case AbortReason::time_limit:
            return "aborted: [calibrate] max_s passed before the sequence ended; raise it";
        case AbortReason::no_movement:
            return "aborted: the valve did not move the pressure up to voltage_max_v; check the "
                   "valve, its fuse and its wiring";
    }
    return "";
}

Sequence::Sequence(const CalibrateParams& p, double dt_s)
    : p_(p), dt_s_(dt_s), ripple_(1.0 / 60.0, 1.0 / 12.0, 1.0 / 23.0, dt_s) {
    capacity_ = static_cast<std::size_t>(std::ceil(p.max_s / dt_s)) + 2;
    rec_.dt_s = dt_s;
    rec_.pressure_pa = std::make_unique_for_overwrite<double[]>(capacity_);
    rec_.voltage_v = std::make_unique_for_overwrite<double[]>(capacity_);
    rec_.moves.reserve(kMaxMoves);
    cum_ = std::make_unique_for_overwrite<double[]>(capacity_ + 1);
}

double Sequence::elapsed_s() const {
    return static_cast<double>(n_.load(std::memory_order_relaxed)) * dt_s_;
}

void Sequence::arm() {
    armed_ = true;
    state_.store(RunState::idle, std::memory_order_release);
    reason_.store(AbortReason::none, std::memory_order_relaxed);
    percent_.store(0.0, std::memory_order_relaxed);
    phase_.store(Phase::idle, std::memory_order_relaxed);
    armed_runs_.fetch_add(1, std::memory_order_release);  // after the state it makes visible
}

void Sequence::reset(double) {
    if (state_.load(std::memory_order_relaxed) == RunState::running) {
        abort(AbortReason::pressure_signal);  // regulation was interrupted in between
        return;
    }
    if (!armed_) return;
    armed_ = false;
    rec_.samples = 0;
    cum_[0] = 0.0;
    rec_.moves.clear();
    rec_.ripple_end = rec_.ripple_start = 0;
    ripple_start_ = capacity_;
    last_u_ = 0.0;
    rec_.open_stop_done = false;
    rec_.noise_bar = 0.0;
    rec_.map_sweeps = 1;
    rec_.window = ripple_.period_samples();
    n_.store(0, std::memory_order_relaxed);
    ripple_.clear();
    rate_[0] = rate_[1] = Rate{};
    probe_rate_bar_s_[0] = probe_rate_bar_s_[1] = 0.0;
    c1_v_[0] = c1_v_[1] = 0.0;
    pairs_[0] = pairs_[1] = 0;
    fine_done_[0] = fine_done_[1] = false;
    until_ = drive_end_ = 0;
    open_ended_ = evaluate_ = false;
    settle_waits_ = 0;
    enter(Phase::ripple, 0);
    state_.store(RunState::running, std::memory_order_release);
}

void Sequence::abort(AbortReason r) {
    const bool running = state_.load(std::memory_order_relaxed) == RunState::running;
    if (!running && !armed_) return;
    armed_ = false;
    finish(RunState::aborted, r);
}

void Sequence::finish(RunState s, AbortReason r) {
    rec_.samples = n_.load(std::memory_order_relaxed);
    op_u_ = 0.0;
    reason_.store(r, std::memory_order_relaxed);
    if (s == RunState::done) {
        phase_.store(Phase::done, std::memory_order_relaxed);
        percent_.store(100.0, std::memory_order_relaxed);
    }
    state_.store(s, std::memory_order_release);
}

std::size_t Sequence::samples_for(double s) const {
    return static_cast<std::size_t>(std::max(1.0, std::round(s / dt_s_)));
}

double Sequence::mean_bar(std::size_t i) const {
    const std::size_t w = std::min(rec_.window, i + 1);
    return (cum_[i + 1] - cum_[i + 1 - w]) / static_cast<double>(w) * kBarPerPa;
}

void Sequence::begin(double u_v, std::size_t drive_n, std::size_t hold_n, MoveKind kind) {
    const std::size_t i = n_.load(std::memory_order_relaxed) - 1;
    op_u_ = u_v;
    drive_end_ = i + drive_n;
    until_ = drive_end_ + hold_n;
    open_ended_ = false;
    evaluate_ = drive_n > 0;
    base_bar_ = mean_bar(i);
    if (drive_n > 0 && rec_.moves.size() < rec_.moves.capacity())
        rec_.moves.push_back({i, drive_end_, u_v, kind, phase(), false});
}

double Sequence::update(const control::ControlInput& in) {
    if (state_.load(std::memory_order_relaxed) != RunState::running) return 0.0;
    // The plant holds this period's voltage over the next dt (PlantIo::write); after missed
    // periods dt is longer. The record stays on the period's grid: this reading at the first
    // index of the stretch (repeated over it), this voltage over all of it, so that every
    // duration is in time.
    const auto k = static_cast<std::size_t>(
        std::clamp(std::round(in.dt_s / dt_s_), 1.0, 1000.0));
    const std::size_t i = n_.load(std::memory_order_relaxed);
    const std::size_t last = i + k - 1;
    if (last + 1 >= capacity_) {
        finish(RunState::aborted, AbortReason::time_limit);
        return 0.0;
    }
    for (std::size_t j = i; j <= last; ++j) {
        rec_.pressure_pa[j] = in.pressure_pa;
        cum_[j + 1] = cum_[j] + in.pressure_pa;
        if (phase() == Phase::ripple && j >= ripple_start_) ripple_.push(in.pressure_pa);
    }
    n_.store(i + 1, std::memory_order_relaxed);  // the decisions are made at index i
    if (!check_limits(i)) return 0.0;
    if (open_ended_) open_ended(i);
    if (!open_ended_ && i >= until_) next_op(i);
    if (state_.load(std::memory_order_relaxed) != RunState::running) return 0.0;
    const double u = open_ended_ || i < drive_end_ ? op_u_ : 0.0;
    for (std::size_t j = i; j <= last; ++j)
        rec_.voltage_v[j] = u;
    // A move ends where its voltage first went to zero (later than planned when a longer
    // period held it).
    if (u == 0.0 && last_u_ != 0.0 && !rec_.moves.empty()) rec_.moves.back().end = i;
    last_u_ = u;
    n_.store(last + 1, std::memory_order_relaxed);
    update_percent(i);
    return u;
}

bool Sequence::check_limits(std::size_t i) {
    const double raw = rec_.pressure_pa[i] * kBarPerPa;
    const double m = mean_bar(i);
    if (m > p_.max_bar + p_.margin_bar || raw > p_.max_bar + 1.0) {
        finish(RunState::aborted, AbortReason::over_limit);
        return false;
    }
    const Phase ph = phase();
    const bool reference = ph == Phase::open_stop || ph == Phase::approach || ph == Phase::back;
    if (!reference && i > rec_.window && m < p_.min_bar - p_.margin_bar) {
        finish(RunState::aborted, AbortReason::under_limit);
        return false;
    }
    return true;
}

void Sequence::evaluate_last(std::size_t i) {
    if (!evaluate_ || rec_.moves.empty()) return;
    evaluate_ = false;
    Move& mv = rec_.moves.back();
    const double delta = mean_bar(i) - base_bar_;
    const int dir = mv.voltage_v > 0 ? 1 : -1;
    mv.moved = dir * delta > rec_.threshold_bar;
    if (!mv.moved || mv.kind == MoveKind::stop || mv.kind == MoveKind::approach) return;
    // r / sqrt(p) is nearly a constant times (u - c0): (16) through the slope of (20).
    const double t_s = static_cast<double>(mv.end - mv.start) * dt_s_;
    const double p_mid = std::max(0.05, 0.5 * (base_bar_ + mean_bar(i)));
    const double y = std::abs(delta) / t_s / std::sqrt(p_mid);
    const double u = std::abs(mv.voltage_v);
    Rate& r = rate_[side(dir)];
    if (mv.kind == MoveKind::probe && (phase() == Phase::breakaway_close ||
                                       phase() == Phase::breakaway_open))
        probe_rate_bar_s_[side(dir)] = std::abs(delta) / t_s;
    // Of the probes, the strongest: its rate depends least on the c0 still unknown.
    if (mv.kind != MoveKind::probe || u >= r.last_u) {
        r.last_y = y;
        r.last_u = u;
    }
    if (mv.kind == MoveKind::pulse) {
        r.pulse_u[r.pulses % Rate::kKept] = u;
        r.pulse_y[r.pulses % Rate::kKept] = y;
        ++r.pulses;
        r.n += 1;
        r.su += u;
        r.sy += y;
        r.suu += u * u;
        r.suy += u * y;
    }
}

double Sequence::c0_guess(int dir) const {
    const Rate& r = rate_[side(dir)];
    const double c1 = c1_v_[side(dir)];
    const double det = r.n * r.suu - r.su * r.su;
    if (r.n >= 2 && det > 1e-3 * r.n * r.n) {
        const double a = (r.n * r.suy - r.su * r.sy) / det;
        const double b = (r.sy - a * r.su) / r.n;
        if (a > 0) return std::clamp(-b / a, 0.0, c1);
    }
    return 0.85 * c1;
}

double Sequence::room_bar(int dir, double p_bar) const {
    return std::max(0.0, dir > 0 ? p_.max_bar - p_bar : p_bar - p_.min_bar);
}

double Sequence::pulse_s_for(int dir, double u_v, double p_bar) const {
    const Rate& r = rate_[side(dir)];
    const double c0 = c0_guess(dir);
    double a = 0.0;
    const double det = r.n * r.suu - r.su * r.su;
    if (r.n >= 2 && det > 1e-3 * r.n * r.n) a = (r.n * r.suy - r.su * r.sy) / det;
    if (!(a > 0.0) && r.last_u > c0 + 0.05) a = r.last_y / (r.last_u - c0);
    if (!(a > 0.0)) return p_.probe_s;
    const double sqrt_p = std::sqrt(std::max(0.3, p_bar));
    double rate_bar_s = a * std::max(0.1, u_v - c0) * sqrt_p;
    // What the pulses measured at this voltage (or above: the valve is no slower there) is
    // worth more than the line through them, whose c0 two close voltages tell poorly: a pulse
    // is never sized slower than one at its voltage was, nor so long that one as fast as the
    // fastest at or above its voltage would take more than half the room to the limit.
    double y_same = 0.0, y_above = 0.0;
    for (int j = 0; j < std::min(r.pulses, Rate::kKept); ++j) {
        if (std::abs(r.pulse_u[j] - u_v) < 0.01) y_same = std::max(y_same, r.pulse_y[j]);
        if (r.pulse_u[j] >= u_v - 0.01) y_above = std::max(y_above, r.pulse_y[j]);
    }
    rate_bar_s = std::max(rate_bar_s, y_same * sqrt_p);
    double t_s = p_.step_bar / rate_bar_s;
    if (y_above > 0.0) t_s = std::min(t_s, kRoomShare * room_bar(dir, p_bar) / (y_above * sqrt_p));
    return std::clamp(t_s, 0.02, 0.6);
}

double Sequence::probe_s_for(int dir, double p_bar) const {
    // A coarse probe only has to show whether the valve moved: once one has moved fast (a fast,
    // sticky valve runs well above c0 as soon as it breaks away), the next are shorter, so that
    // the bisection's moves, all one way, keep within the limits.
    const double rate = probe_rate_bar_s_[side(dir)];
    if (!(rate > 0.0)) return p_.probe_s;
    const double t_s =
        std::min({p_.probe_s, kProbeMoveBar / rate, kRoomShare * room_bar(dir, p_bar) / rate});
    return std::max(kShortestProbeS, t_s);
}

double Sequence::voltage_low(int dir) const {
    const double c1 = c1_v_[side(dir)];
    const double u = std::max(c1 + 0.5, c1 + 0.4 * (p_.voltage_max_v - c1));
    return std::min(u, p_.voltage_max_v - 0.3);
}

void Sequence::enter(Phase ph, std::size_t i) {
    phase_.store(ph, std::memory_order_relaxed);
    phase_start_ = i;
    count_ = 0;
    lo_v_ = 0.0;
    hi_v_ = p_.voltage_max_v;
    low_seen_ = false;
    going_ = 1;
    approach_pulsed_ = approach_ended_ = false;
}

bool Sequence::settle_first(std::size_t i) {
    // A probe is judged by the change over its hold: the tail of the move before it (the
    // accumulator's lag, up to a few tenths of a second) must be over first, or a probe that did
    // not move reads as one that did and the bisection runs below c1.
    const Phase ph = phase();
    const bool probing = ph == Phase::breakaway_close || ph == Phase::breakaway_open ||
                         ph == Phase::breakaway_fine_close || ph == Phase::breakaway_fine_open;
    const std::size_t look = samples_for(kSettleLookS);
    if (!probing || i < look + rec_.window || settle_waits_ >= kSettleMaxWaits) return false;
    if (std::abs(mean_bar(i) - mean_bar(i - look)) < 0.25 * rec_.threshold_bar) return false;
    ++settle_waits_;
    begin(0.0, 0, look, MoveKind::pulse);
    return true;
}

void Sequence::next_op(std::size_t i) {
    evaluate_last(i);
    if (state_.load(std::memory_order_relaxed) == RunState::running && settle_first(i)) return;
    settle_waits_ = 0;
    while (state_.load(std::memory_order_relaxed) == RunState::running) {
        if (plan(i)) return;
        Phase next = Phase::done;
        switch (phase()) {
            case Phase::ripple:
                // The breakaway that moves the pressure towards the middle goes first.
                next = mean_bar(i) > 0.5 * (p_.min_bar + p_.max_bar) ? Phase::breakaway_open
                                                                     : Phase::breakaway_close;
                break;
            case Phase::breakaway_close:
                next = c1_v_[1] > 0.0 ? Phase::speed : Phase::breakaway_open;
                break;
            case Phase::breakaway_open:
                next = c1_v_[0] > 0.0 ? Phase::speed : Phase::breakaway_close;
                break;
            case Phase::speed:
                next = Phase::map;
                break;
            case Phase::map:
            case Phase::breakaway_fine_close:
            case Phase::breakaway_fine_open:
                next = after_map(i);
                break;
            case Phase::open_stop:
                next = Phase::approach;
                break;
            case Phase::approach:
                next = Phase::back;
                break;
            default:
                next = Phase::done;
        }
        if (next == Phase::done) {
            finish(RunState::done, AbortReason::none);
            return;
        }
        enter(next, i);
    }
}

bool Sequence::plan(std::size_t i) {
    switch (phase()) {
        case Phase::ripple:
            if (count_++ > 0) {
                rec_.ripple_start = ripple_start_;
                rec_.ripple_end = i;
                rec_.window = ripple_.period_samples();
                // Make the window a whole number of ripple periods of at least 60 ms.
                const std::size_t per = rec_.window;
                rec_.window = per * std::max<std::size_t>(1, (samples_for(0.06) + per - 1) / per);
                // The noise of the window's mean: successive windows' differences.
                double s2 = 0.0;
                int k = 0;
                for (std::size_t j = ripple_start_ + 2 * rec_.window; j < i;
                     j += rec_.window, ++k) {
                    const double d = mean_bar(j) - mean_bar(j - rec_.window);
                    s2 += d * d;
                }
                const double sd = k > 0 ? std::sqrt(s2 / (2.0 * k)) : 0.0;
                rec_.threshold_bar = std::max(0.008, 6.0 * sd);
                rec_.noise_bar =
                    sensor_noise_bar(rec_.pressure_pa.get() + ripple_start_, i - ripple_start_);
                rec_.map_sweeps = rec_.noise_bar > kNoisySensorBar ? 2 : 1;
                return false;
            }
            // The boom has just been opened: let it settle before the ripple is measured.
            ripple_start_ = i + samples_for(kSettleS);
            begin(0.0, 0, samples_for(kSettleS + p_.ripple_s), MoveKind::pulse);
            return true;
        case Phase::breakaway_close:
            return plan_breakaway(i, 1);
        case Phase::breakaway_open:
            return plan_breakaway(i, -1);
        case Phase::speed:
            return plan_speed(i);
        case Phase::map:
            return plan_map(i);
        case Phase::breakaway_fine_close:
            return plan_fine(i, 1);
        case Phase::breakaway_fine_open:
            return plan_fine(i, -1);
        case Phase::open_stop:
            return plan_stop(i);
        case Phase::approach:
            return plan_approach(i);
        case Phase::back:
            return plan_back(i);
        default:
            return false;
    }
}

bool Sequence::plan_breakaway(std::size_t i, int dir) {
    if (count_ > 0) {
        const Move& mv = rec_.moves.back();
        (mv.moved ? hi_v_ : lo_v_) = std::abs(mv.voltage_v);
    }
    if (count_ >= p_.probes) {
        double* bracket = dir > 0 ? rec_.c1_bracket_close : rec_.c1_bracket_open;
        bracket[0] = lo_v_;
        bracket[1] = hi_v_;
        if (hi_v_ >= p_.voltage_max_v) {
            finish(RunState::aborted, AbortReason::no_movement);
            return true;
        }
        c1_v_[side(dir)] = 0.5 * (lo_v_ + hi_v_);
        return false;
    }
    ++count_;
    begin(dir * 0.5 * (lo_v_ + hi_v_), samples_for(probe_s_for(dir, mean_bar(i))),
          samples_for(p_.probe_hold_s), MoveKind::probe);
    return true;
}

Phase Sequence::after_map(std::size_t i) const {
    const bool up = mean_bar(i) < 0.5 * (p_.min_bar + p_.max_bar);
    if (!fine_done_[0] && (up || fine_done_[1])) return Phase::breakaway_fine_close;
    if (!fine_done_[1]) return Phase::breakaway_fine_open;
    return p_.open_stop ? Phase::open_stop : Phase::done;
}

bool Sequence::plan_fine(std::size_t i, int dir) {
    // Between c0 (from the speed pulses) and the coarse bracket's top, each probe long enough
    // that a valve that broke away would show.
    const int probes = std::max(3, p_.probes - 3);
    double* bracket = dir > 0 ? rec_.c1_bracket_close : rec_.c1_bracket_open;
    const double c0 = c0_guess(dir);
    if (count_ == 0) {
        lo_v_ = std::max(0.0, c0 - 0.15);
        hi_v_ = bracket[1];
    } else {
        const Move& mv = rec_.moves.back();
        (mv.moved ? hi_v_ : lo_v_) = std::abs(mv.voltage_v);
    }
    if (count_ >= probes) {
        bracket[0] = lo_v_;
        bracket[1] = hi_v_;
        c1_v_[side(dir)] = 0.5 * (lo_v_ + hi_v_);
        fine_done_[side(dir)] = true;
        return false;
    }
    ++count_;
    const double u = 0.5 * (lo_v_ + hi_v_);
    const Rate& r = rate_[side(dir)];
    const double det = r.n * r.suu - r.su * r.su;
    const double a = r.n >= 2 && det > 1e-3 * r.n * r.n ? (r.n * r.suy - r.su * r.sy) / det : 0.0;
    // As long as a move that broke away stays under a few tenths of a bar even if c0 is 0.2 V
    // lower than its guess: near c0 that is the longest probe, which shows the smallest drive.
    double t_s = 0.5;
    if (a > 0.0)
        t_s = kFineMoveBar / (a * std::max(0.05, u - (c0 - 0.2)) *
                              std::sqrt(std::max(0.3, mean_bar(i))));
    begin(dir * u, samples_for(std::clamp(t_s, p_.probe_s, 0.5)), samples_for(p_.probe_hold_s),
          MoveKind::probe);
    return true;
}

bool Sequence::plan_speed(std::size_t i) {
    constexpr int kPulses = 8;  // two pairs each way, each pair at the high and the low voltage
    if (count_ >= kPulses) return false;
    const double p = mean_bar(i);
    if (count_ % 2 == 0) {
        int dir = p < 0.5 * (p_.min_bar + p_.max_bar) ? 1 : -1;
        if (pairs_[side(dir)] >= 2) dir = -dir;
        pair_dir_ = dir;
    }
    const int dir = pair_dir_;
    // Pair 1: high then low; pair 2: low then high.
    const bool high = (count_ % 2 == 0) == (pairs_[side(dir)] == 0);
    const double u = high ? p_.voltage_max_v : voltage_low(dir);
    if (count_ % 2 == 1) ++pairs_[side(dir)];
    ++count_;
    begin(dir * u, samples_for(pulse_s_for(dir, u, p)), samples_for(p_.pulse_hold_s),
          MoveKind::pulse);
    return true;
}

bool Sequence::plan_map(std::size_t i) {
    const double p = mean_bar(i);
    // The map steepens towards the top faster than the rate's sqrt(p) scaling: turn back with
    // room for a step and a half.
    const double top = p_.max_bar - p_.margin_bar - 1.5 * p_.step_bar;
    const double bottom = p_.min_bar + p_.margin_bar + 0.5 * p_.step_bar;
    if (p_.map_points == 0) return false;
    if (count_ == 0) second_sweep_ = false;
    if (going_ > 0 && p > top) going_ = -1;
    if (!second_sweep_) {
        if (count_ < p_.map_points && !(going_ < 0 && p < bottom)) {
            ++count_;
        } else {
            // On a noisy signal, if there is time: on to the end of the range and back here,
            // so that the phases after the map start where they would have.
            if (rec_.map_sweeps < 2 ||
                static_cast<double>(i) * dt_s_ > kSecondSweepBefore * p_.max_s)
                return false;
            second_sweep_ = true;
            sweep_turned_ = false;
            sweep_pulses_ = 0;
            sweep_end_bar_ = p;
        }
    }
    if (second_sweep_) {
        // To the end of the range the first sweep was going to (the other one if it ended at
        // one), then back to where it ended.
        if (going_ < 0 && p < bottom) going_ = 1, sweep_turned_ = sweep_pulses_ > 0;
        if (going_ > 0 && p > top) going_ = -1, sweep_turned_ = sweep_pulses_ > 0;
        if (sweep_turned_ && std::abs(p - sweep_end_bar_) < 0.5 * p_.step_bar) return false;
        if (count_ >= 3 * p_.map_points) return false;
        ++count_;
        ++sweep_pulses_;
    }
    const double u = p_.voltage_max_v;
    begin(going_ * u, samples_for(pulse_s_for(going_, u, p)), samples_for(p_.pulse_hold_s),
          MoveKind::pulse);
    return true;
}

bool Sequence::plan_stop(std::size_t i) {
    if (count_++ > 0) {
        stop_level_bar_ = mean_bar(i);
        rec_.open_stop_done = true;
        return false;
    }
    begin(-p_.voltage_max_v, 1, 0, MoveKind::stop);
    open_ended_ = true;
    return true;
}

bool Sequence::plan_approach(std::size_t i) {
    if (count_ == 0) {
        // Slow enough that the pressure, seen one delay late, cannot overshoot far: with the
        // slope of sqrt(p) per volt-second measured in the range, the run past the onset is
        // bounded.
        const double c0 = c0_guess(1);
        const Rate& r = rate_[0];
        const double a = r.last_u > c0 + 0.05 ? r.last_y / (r.last_u - c0) : 0.0;
        double u = p_.voltage_max_v;
        if (a > 0.0) {
            const double reach_s = 0.45 + static_cast<double>(rec_.window) * dt_s_;
            const double budget_bar = std::max(0.5, 0.5 * (p_.min_bar + p_.max_bar) - kStopLowBar);
            u = c0 + budget_bar / (a * std::sqrt(0.5 * (p_.min_bar + p_.max_bar)) * reach_s);
        }
        approach_pulsed_ = u < c1_v_[0] + 0.3;
        if (!approach_pulsed_) {
            ++count_;
            begin(std::min(u, p_.voltage_max_v), 1, 0, MoveKind::approach);
            open_ended_ = true;
            return true;
        }
        // A sticky valve does not run that slowly: it starts only at c1, well above c0. Pulses
        // at voltage_max_v instead, as far apart that their mean run is that of u, each short
        // against the delay: the run past the onset is bounded the same way, and every pulse
        // runs far above c0, so that its travel is told by c0 as well as the map's pulses are.
        const double duty = std::clamp((u - c0) / (p_.voltage_max_v - c0), 0.02, 1.0);
        approach_on_s_ = std::max(kApproachPulseS, duty * kApproachPeriodS);
        approach_off_s_ = approach_on_s_ * (1.0 / duty - 1.0);
    }
    if (!approach_pulsed_) return count_++ > 0 ? false : true;
    if (approach_ended_) return false;
    if (count_ > 0 && mean_bar(i) > stop_level_bar_ + kStopLowBar) {
        // The pressure came: hold for the steady point.
        approach_ended_ = true;
        begin(0.0, 0, samples_for(p_.pulse_hold_s), MoveKind::approach);
        return true;
    }
    ++count_;
    begin(p_.voltage_max_v, samples_for(approach_on_s_), samples_for(approach_off_s_),
          MoveKind::approach);
    return true;
}

bool Sequence::plan_back(std::size_t i) {
    const double p = mean_bar(i);
    if (count_ >= 8 || p >= p_.min_bar + p_.step_bar) return false;
    ++count_;
    const double u = p_.voltage_max_v;
    begin(u, samples_for(pulse_s_for(1, u, std::max(p, p_.min_bar))), samples_for(p_.pulse_hold_s),
          MoveKind::pulse);
    return true;
}

void Sequence::open_ended(std::size_t i) {
    Move& mv = rec_.moves.back();
    bool end = false;
    if (phase() == Phase::open_stop) {
        if (!low_seen_ && mean_bar(i) < kStopLowBar) {
            low_seen_ = true;
            low_since_ = i;
        }
        end = low_seen_ && i >= low_since_ + samples_for(p_.open_stop_s);
    } else {
        end = mean_bar(i) > stop_level_bar_ + kStopLowBar;
    }
    if (!end) return;
    open_ended_ = false;
    mv.end = i;
    drive_end_ = i;
    until_ = i + samples_for(phase() == Phase::open_stop ? 0.3 : p_.pulse_hold_s);
    evaluate_ = false;
}

void Sequence::update_percent(std::size_t i) {
    // Weights of the phases in a typical run; the percentage only grows.
    const bool stop = p_.open_stop;
    double before = 0.0, weight = 0.0, frac = 0.0;
    const double total = stop ? 100.0 : 70.0;
    const double in_phase = static_cast<double>(i - phase_start_) * dt_s_;
    switch (phase()) {
        case Phase::ripple:
            weight = 5, frac = in_phase / (p_.ripple_s + kSettleS);
            break;
        case Phase::breakaway_close:
        case Phase::breakaway_open:
            before = 5 + (phase() == Phase::breakaway_open ? 15 : 0);
            weight = 15, frac = count_ / static_cast<double>(p_.probes);
            break;
        case Phase::speed:
            before = 35, weight = 20, frac = count_ / 8.0;
            break;
        case Phase::map:
            before = 55, weight = 8,
            frac = count_ / std::max(1.0, double(p_.map_points * rec_.map_sweeps));
            break;
        case Phase::breakaway_fine_close:
        case Phase::breakaway_fine_open:
            before = 63 + (fine_done_[0] || fine_done_[1] ? 3.5 : 0.0), weight = 3.5,
            frac = count_ / 5.0;
            break;
        case Phase::open_stop:
            before = 70, weight = 10, frac = in_phase / (p_.open_stop_s + 5.0);
            break;
        case Phase::approach:
            before = 80, weight = 10, frac = in_phase / 15.0;
            break;
        case Phase::back:
            before = 90, weight = 10, frac = count_ / 3.0;
            break;
        default:
            return;
    }
    const double pct = 100.0 * (before + weight * std::clamp(frac, 0.0, 0.95)) / total;
    if (pct > percent_.load(std::memory_order_relaxed))
        percent_.store(std::min(99.0, pct), std::memory_order_relaxed);
}

}  // namespace sprayd::calibrate

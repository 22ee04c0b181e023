#include "control/boom_switch.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "model/plant_params.hpp"

namespace sprayd::control {

namespace {
constexpr double kPeakWindowS = 0.08;   // one ripple period of a two-piston pump at 375 rpm
constexpr double kMeanWindowS = 0.08;   // the reading the pre-move judges, over a ripple period
constexpr double kSlopeWindowS = 0.08;  // the fall the boom shows is judged over a ripple period
// The pre-move aims at the set-point's angle with the new nozzles, and never at an angle from
// which the closed boom would read more than this share of the limit.
constexpr double kAimShareOfLimit = 0.9;
// The boom has shown a drive once it has fallen this share of the way to the aim.
constexpr double kShownShare = 0.1;

double nozzle_conductance(const rate::NozzleRating& n) {
    return n.pressure_bar > 0.0 ? n.flow_lpm / std::sqrt(n.pressure_bar) : 0.0;
}
}  // namespace

double pressure_after_closing_bar(double pressure_bar, int closing, double pump_flow_lpm,
                                  const rate::NozzleRating& n) {
    const double s = std::sqrt(std::max(0.0, pressure_bar));
    const double closed_lpm = std::max(0, closing) * nozzle_conductance(n) * s;
    const double return_lpm = pump_flow_lpm - closed_lpm;
    if (return_lpm <= 0.0) return std::numeric_limits<double>::infinity();
    const double s_after = pump_flow_lpm * s / return_lpm;
    return s_after * s_after;
}

double closing_gate_bar(double limit_bar, int closing, double pump_flow_lpm,
                        const rate::NozzleRating& n) {
    // The inverse: sqrt(p) = Q L / (Q + closing k L), L = sqrt(limit).
    const double l = std::sqrt(std::max(0.0, limit_bar));
    const double s =
        pump_flow_lpm * l / (pump_flow_lpm + std::max(0, closing) * nozzle_conductance(n) * l);
    return s * s;
}

double return_resistance(double pressure_bar, int open, double pump_flow_lpm,
                         const rate::NozzleRating& n) {
    const double s = std::sqrt(std::max(0.0, pressure_bar));
    const double return_lpm = pump_flow_lpm - std::max(0, open) * nozzle_conductance(n) * s;
    return return_lpm > 0.0 ? s / return_lpm : std::numeric_limits<double>::infinity();
}

double design_open_speed(double voltage_v, const model::ReducedParams& d, int nozzles,
                         const rate::NozzleRating& n) {
    const double k = nozzle_conductance(n);
    if (nozzles <= 0 || k <= 0.0 || d.alpha == 0.0) return 0.0;
    const double rn = 1.0 / (nozzles * k);
    const double deg_per_rn = d.gamma_deg - d.beta / d.alpha;  // R_n / b_return, deg (20)
    const double deg_s = d.km_deg_per_vs * std::max(0.0, std::abs(voltage_v) - d.c0_v);  // (16)
    return deg_per_rn > 0.0 ? rn / deg_per_rn * deg_s : 0.0;
}

double design_open_speed(double voltage_v) {
    constexpr int kDesignNozzles = 48;  // Table II's boom
    return design_open_speed(voltage_v, model::ReducedParams{}, kDesignNozzles,
                             rate::NozzleRating{});
}

BoomSwitch::BoomSwitch(const BoomSwitchParams& p, const rate::NozzleRating& n)
    : p_(p), nozzle_(n), speed_(p.prior_speed) {}

BoomSwitch::Window BoomSwitch::window(double t_s, double pressure_bar) {
    t_[next_] = t_s;
    bar_[next_] = pressure_bar;
    next_ = (next_ + 1) % kSamples;
    count_ = std::min(count_ + 1, kSamples);
    Window w{pressure_bar, 0.0};
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 0; i < count_; ++i) {
        const double age = t_s - t_[i];
        if (age <= kPeakWindowS) w.peak_bar = std::max(w.peak_bar, bar_[i]);
        if (age <= kMeanWindowS) {
            sum += bar_[i];
            ++n;
        }
    }
    w.mean_bar = n > 0 ? sum / n : pressure_bar;
    mean_[(next_ + kSamples - 1) % kSamples] = w.mean_bar;
    return w;
}

double BoomSwitch::mean_ago(double t_s, double ago_s) const {
    std::size_t best = (next_ + kSamples - 1) % kSamples;
    for (std::size_t k = 1; k <= count_; ++k) {
        const std::size_t i = (next_ + kSamples - k) % kSamples;
        best = i;
        if (t_s - t_[i] >= ago_s) break;
    }
    return mean_[best];
}

void BoomSwitch::start_drive(double t_s, double f_now) {
    driving_ = true;
    drive_t0_s_ = t_s;
    drive_f0_ = f_now;
    stop_s_ = -1.0;
    shown_s_ = -1.0;
    drive_speed_ = 0.0;
}

// The pre-move, one period: whether the valve is driven open. At the valve's speed (learnt from
// earlier closures, else as this drive shows it) the drive stops where the valve reaches the
// aim, before the boom shows it (the mount's delay); held short of the gate once the boom has
// shown the whole drive, it is driven again.
bool BoomSwitch::drive(double t_s, double f_seen, double f_aim) {
    const double move = drive_f0_ - f_aim;
    if (shown_s_ < 0.0 && drive_f0_ - f_seen > kShownShare * std::max(move, 0.0) &&
        drive_f0_ > f_seen) {
        shown_s_ = t_s;
        shown_f_ = f_seen;
    }
    // The boom's fastest fall over a ripple period (of ripple-period means) since it showed the
    // drive: the valve's speed once the hydraulic lag has taken up the start of the move.
    if (shown_s_ >= 0.0 && t_s - shown_s_ >= kSlopeWindowS) {
        const double f_before = return_resistance(mean_ago(t_s, kSlopeWindowS),
                                                  applied_nozzles_, p_.pump_flow_lpm, nozzle_);
        drive_speed_ = std::max(drive_speed_, (f_before - f_seen) / kSlopeWindowS);
    }
    if (driving_) {
        // Learnt from a closure before; else as this drive shows it; else the design's.
        const double v = learnt_ || drive_speed_ <= 0.0 ? speed_ : drive_speed_;
        const bool reached = v > 0.0 && drive_f0_ - v * (t_s - drive_t0_s_) <= f_aim;
        if (reached || f_seen <= f_aim || move <= 0.0) {
            driving_ = false;
            stop_s_ = t_s;
        }
        return driving_;
    }
    // Held. The boom shows the valve slower than the drive was timed for: at the speed it
    // shows, the valve stopped short of the aim, and the drive goes on from there. Or the boom
    // has shown all of the drive and the gate is still not reached: it goes on from what the
    // boom shows.
    if (drive_speed_ > 0.0 && drive_speed_ < 0.8 * speed_) {
        const double f_stopped = drive_f0_ - drive_speed_ * (stop_s_ - drive_t0_s_);
        speed_ = drive_speed_;
        learnt_ = true;
        if (f_stopped > f_aim) {
            start_drive(t_s, f_stopped);
            return true;
        }
    }
    const double shown_after_s = shown_s_ >= 0.0 ? shown_s_ - drive_t0_s_ : seen_after_s_;
    if (t_s - stop_s_ > std::max(shown_after_s, 0.05) + kSlopeWindowS) {
        if (drive_speed_ > 0.0) {
            speed_ = drive_speed_;
            learnt_ = true;
        }
        start_drive(t_s, f_seen);
        return true;
    }
    return false;
}

void BoomSwitch::apply(std::uint32_t target, int target_nozzles) {
    if (waiting_ && shown_s_ >= 0.0 && drive_speed_ > 0.0) {
        // What the boom showed of this closure's drive is the valve's opening speed next time.
        speed_ = learnt_ ? 0.5 * (speed_ + drive_speed_) : drive_speed_;
        learnt_ = true;
        seen_after_s_ = shown_s_ - drive_t0_s_;
    }
    applied_ = target;
    applied_nozzles_ = target_nozzles;
    waiting_ = false;
    driving_ = false;
}

BoomSwitch::Decision BoomSwitch::step(double t_s, double pressure_bar, bool signal_ok,
                                      std::uint32_t target, int target_nozzles,
                                      double setpoint_bar) {
    const Window w = window(t_s, pressure_bar);
    if (target == 0u) target_nozzles = 0;
    const int closing = applied_nozzles_ - target_nozzles;
    Decision d;
    if (target == applied_ || closing <= 0 || p_.limit_bar <= 0.0 || !signal_ok) {
        // No closure (the same boom, sections opening, as many opening as closing), the
        // strategy off, or a reading that cannot be judged: the boom switches as asked.
        apply(target, target_nozzles);
    } else {
        gate_bar_ = closing_gate_bar(p_.limit_bar, closing, p_.pump_flow_lpm, nozzle_);
        // The boom shows the valve late: once it shows the gate, the valve itself is further
        // open, and the closure lands lower still.
        if (w.peak_bar <= gate_bar_ || (waiting_ && t_s - wait_since_s_ >= p_.max_wait_s)) {
            apply(target, target_nozzles);
        } else {
            const double f_seen =
                return_resistance(w.mean_bar, applied_nozzles_, p_.pump_flow_lpm, nozzle_);
            double f_aim = return_resistance(kAimShareOfLimit * p_.limit_bar, target_nozzles,
                                             p_.pump_flow_lpm, nozzle_);
            if (setpoint_bar > 0.0 && target_nozzles > 0)
                f_aim = std::min(f_aim, return_resistance(setpoint_bar, target_nozzles,
                                                          p_.pump_flow_lpm, nozzle_));
            if (!waiting_) {
                waiting_ = true;
                wait_since_s_ = t_s;
                start_drive(t_s, f_seen);
            }
            d.open_valve = drive(t_s, f_seen, f_aim);
        }
    }
    d.sections = applied_;
    d.nozzles = applied_ == 0u ? 0 : applied_nozzles_;
    d.waiting = waiting_;
    return d;
}

}  // namespace sprayd::control

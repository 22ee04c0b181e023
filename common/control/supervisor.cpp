#include "control/supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::control {

std::string_view mode_name(Mode m) {
    switch (m) {
        case Mode::off:
            return "off";
        case Mode::manual:
            return "manual";
        case Mode::pressure:
            return "pressure";
        case Mode::rate:
            return "rate";
    }
    return "off";
}

std::optional<Mode> parse_mode(std::string_view s) {
    for (Mode m : {Mode::off, Mode::manual, Mode::pressure, Mode::rate})
        if (mode_name(m) == s) return m;
    return std::nullopt;
}

std::string_view alarm_code(Alarm a) {
    switch (a) {
        case Alarm::overpressure:
            return "overpressure";
        case Alarm::pressure_lost:
            return "pressure_lost";
        case Alarm::pressure_out_of_range:
            return "pressure_out_of_range";
        case Alarm::pressure_stuck:
            return "pressure_stuck";
        case Alarm::too_fast:
            return "too_fast";
        case Alarm::too_slow:
            return "too_slow";
        case Alarm::speed_fallback:
            return "speed_fallback";
        case Alarm::off_target:
            return "off_target";
        case Alarm::plant_io:
            return "plant_io";
        case Alarm::count:
            break;
    }
    return "unknown";
}

std::string_view alarm_message(Alarm a) {
    switch (a) {
        case Alarm::overpressure:
            return "Pressure above the limit: the valve is being driven open.";
        case Alarm::pressure_lost:
            return "No reading from the pressure transducer: regulation stopped, valve holds.";
        case Alarm::pressure_out_of_range:
            return "Pressure signal out of range (open circuit or short): regulation stopped, "
                   "valve holds.";
        case Alarm::pressure_stuck:
            return "Pressure signal does not change while the valve moves: regulation stopped, "
                   "valve holds.";
        case Alarm::too_fast:
            return "Too fast for this rate: the nozzles are at their highest pressure. Slow down "
                   "or fit larger nozzles.";
        case Alarm::too_slow:
            return "Too slow for this rate: the nozzles are at their lowest pressure. Speed up "
                   "or fit smaller nozzles.";
        case Alarm::speed_fallback:
            return "The preferred speed source is lost: the speed comes from the next one in "
                   "the configured order (see speed_source), or there is none and rate mode "
                   "holds the valve.";
        case Alarm::off_target:
            return "Pressure off target: regulating, it has stayed far from the set-point for "
                   "seconds. Check for blocked nozzles or filters, the pump and the valve.";
        case Alarm::plant_io:
            return "The plant's bus failed (the motor command could not be sent, or the bus "
                   "could not be read): regulation stopped, valve holds. Check the CAN cable, "
                   "the interface (ip link) and the motor driver.";
        case Alarm::count:
            break;
    }
    return "";
}

Supervisor::Supervisor(const SafetyParams& s, const RegulationParams& r,
                       const rate::NozzleRating& n)
    : safe_(s),
      reg_(r),
      nozzle_(n),
      boom_(BoomSwitchParams{s.switch_limit_bar, s.switch_max_wait_s, s.pump_flow_lpm,
                             design_open_speed(s.open_voltage_v)},
            n) {}

void Supervisor::set_mode(Mode m) {
    mode_ = m;
    jog_until_s_ = -1.0;
}

void Supervisor::jog(int dir, double ms, double now_s) {
    if (mode_ != Mode::manual) return;
    jog_dir_ = dir > 0 ? 1 : -1;
    jog_until_s_ = now_s + ms * 1e-3;
}

void Supervisor::set_design(const model::ReducedParams& design, int nozzles) {
    boom_.set_prior_speed(design_open_speed(safe_.open_voltage_v, design, nozzles, nozzle_));
}

void Supervisor::set_controller(Controller* c) {
    controller_ = c;
    was_regulating_ = false;  // the next regulating period starts it afresh: bumpless
}

bool is_safety_alarm(Alarm a) {
    switch (a) {
        case Alarm::overpressure:
        case Alarm::pressure_lost:
        case Alarm::pressure_out_of_range:
        case Alarm::pressure_stuck:
        case Alarm::plant_io:
            return true;
        default:
            return false;
    }
}

void Supervisor::raise(Alarm a, bool on, double t) {
    const auto bit = 1u << static_cast<unsigned>(a);
    if (on && !(alarms_ & bit) && !(latched_ & bit)) since_[static_cast<std::size_t>(a)] = t;
    if (on && is_safety_alarm(a)) latched_ |= bit;
    alarms_ = on ? (alarms_ | bit) : (alarms_ & ~bit);
}

bool Supervisor::signal_ok(const SupervisorInput& in) {
    const double t = in.t_s;
    const double dt = started_ ? t - last_t_ : 0.0;
    if (!started_) {
        last_fresh_s_ = last_change_s_ = t;
        last_raw_ = in.pressure_pa;
        started_ = true;
    }
    if (in.pressure_fresh) last_fresh_s_ = t;
    const bool lost = t - last_fresh_s_ > safe_.signal_timeout_s;
    // The range is judged on each new reading and holds until the next one: a transducer that
    // sends every 10 ms must not look good in the periods between its frames.
    if (in.pressure_fresh) {
        const double bar = in.pressure_pa * 1e-5;
        range_bad_ = bar < safe_.signal_min_bar || bar > safe_.signal_max_bar;
    }
    const bool out_of_range = range_bad_;
    if (in.pressure_fresh && in.pressure_pa != last_raw_) {
        last_raw_ = in.pressure_pa;
        last_change_s_ = t;
        driven_s_since_change_ = 0.0;
    } else if (std::abs(last_voltage_) >= 3.0) {
        driven_s_since_change_ += dt;
    }
    const bool stuck =
        safe_.stuck_s > 0.0 && t - last_change_s_ >= safe_.stuck_s && driven_s_since_change_ >= 0.1;
    const bool bad_now = out_of_range || stuck;
    // Debounce: out of range or stuck must last debounce_s; lost has its own timeout.
    if (bad_now) {
        if (bad_since_s_ < 0.0) bad_since_s_ = t;
    } else {
        bad_since_s_ = -1.0;
    }
    const bool bad = bad_since_s_ >= 0.0 && t - bad_since_s_ >= safe_.debounce_s;
    raise(Alarm::pressure_lost, lost, t);
    raise(Alarm::pressure_out_of_range, bad && out_of_range, t);
    raise(Alarm::pressure_stuck, bad && stuck && !out_of_range, t);
    if (!bad_now && !lost) {
        raise(Alarm::pressure_out_of_range, false, t);
        raise(Alarm::pressure_stuck, false, t);
    }
    // Keep a fault latched while its alarm is up and the reading has not recovered.
    return !lost && !alarm(Alarm::pressure_out_of_range) && !alarm(Alarm::pressure_stuck) &&
           !bad_now;
}

SupervisorOutput Supervisor::step(const SupervisorInput& in) {
    SupervisorOutput out;
    const double t = in.t_s;
    const bool signal = signal_ok(in);
    raise(Alarm::plant_io, !in.plant_ok, t);
    raise(Alarm::speed_fallback, in.speed_fallback, t);
    // The speed the rate follows, filtered (a first-order lag).
    const double v_in = in.speed_valid ? in.speed_kmh : 0.0;
    const double k =
        reg_.speed_filter_s > 0.0 ? 1.0 - std::exp(-in.dt_s / reg_.speed_filter_s) : 1.0;
    v_filt_kmh_ += k * (v_in - v_filt_kmh_);
    out.speed_filtered_kmh = v_filt_kmh_;
    last_t_ = t;
    out.sections = mode_ == Mode::off ? 0u : sections_;

    // Overpressure: always on, whatever the mode, while the signal is believable.
    const double bar = in.pressure_pa * 1e-5;
    if (signal && bar > safe_.overpressure_bar) {
        if (over_since_s_ < 0.0) over_since_s_ = t;
    } else {
        over_since_s_ = -1.0;
    }
    if (over_since_s_ >= 0.0 && t - over_since_s_ >= 0.005) raise(Alarm::overpressure, true, t);
    if (alarm(Alarm::overpressure)) {
        if (signal && bar < safe_.overpressure_clear_bar) {
            if (under_since_s_ < 0.0) under_since_s_ = t;
            if (t - under_since_s_ >= safe_.overpressure_clear_s)
                raise(Alarm::overpressure, false, t);
        } else {
            under_since_s_ = -1.0;
        }
    }

    // The active set-point.
    bool want_regulation = false;
    if (mode_ == Mode::pressure) {
        out.setpoint_pa = setpoint_bar_ * 1e5;
        want_regulation = true;
        raise(Alarm::too_fast, false, t);
        raise(Alarm::too_slow, false, t);
    } else if (mode_ == Mode::rate) {
        const double v = v_filt_kmh_;
        // Nothing is sprayed with the boom closed: no rate to keep, no rate alarms.
        if (v < reg_.sprayer_off_below_kmh) out.sections = 0;  // the boom closes when stopping
        const bool spraying =
            out.sections != 0 && (in.nozzles_total <= 0 || in.nozzles_for_sections > 0);
        if (v >= reg_.regulation_off_below_kmh) {
            // The set-point is shown even with the boom closed; it is kept once spraying.
            const double p = rate::pressure_for_rate_bar(nozzle_, rate_lha_, v);
            raise(Alarm::too_fast, spraying && p > reg_.max_bar, t);
            raise(Alarm::too_slow, spraying && p < reg_.min_bar, t);
            const double target = std::clamp(p, reg_.min_bar, reg_.max_bar);
            // Rate-limited, so that a jump in the speed reading does not jump the valve.
            const double step = reg_.setpoint_rate_bar_s * in.dt_s;
            rate_sp_bar_ = rate_sp_bar_ < 0.0
                               ? target
                               : rate_sp_bar_ + std::clamp(target - rate_sp_bar_, -step, step);
            out.setpoint_pa = rate_sp_bar_ * 1e5;
            want_regulation = spraying;
        } else {
            rate_sp_bar_ = -1.0;
            raise(Alarm::too_fast, false, t);
            raise(Alarm::too_slow, false, t);
        }
    } else {
        raise(Alarm::too_fast, false, t);
        raise(Alarm::too_slow, false, t);
    }

    // The section valves: a closure that would pass the switching limit waits while the valve
    // opens (boom_switch.hpp); what they do this period is the boom the controller is told of.
    const BoomSwitch::Decision sw =
        boom_.step(t, bar, signal && in.plant_ok, out.sections, in.nozzles_for_sections,
                   want_regulation ? out.setpoint_pa * 1e-5 : 0.0);
    out.sections = sw.sections;
    out.switch_waiting = sw.waiting;

    double u = 0.0;
    ControlInput ci;
    ci.t_s = t;
    ci.dt_s = in.dt_s;
    ci.pressure_pa = in.pressure_pa;
    ci.setpoint_pa = out.setpoint_pa;
    ci.nozzles_open = sw.nozzles;  // the boom as it is
    ci.nozzles_total = in.nozzles_total;
    if (alarm(Alarm::overpressure)) {
        u = -safe_.open_voltage_v;  // drive open
        jog_until_s_ = -1.0;  // a jog into overpressure ends here: it does not close it again
    } else if (sw.waiting) {
        u = sw.open_valve ? -safe_.open_voltage_v : 0.0;  // open before the sections close
    } else if (!signal || !in.plant_ok) {
        u = 0.0;  // regulation stops, the valve holds
    } else if (want_regulation && controller_ != nullptr) {
        if (!was_regulating_) controller_->reset(in.pressure_pa);
        u = controller_->update(ci);
        out.regulating = true;
    } else if (mode_ == Mode::manual && t < jog_until_s_) {
        u = jog_dir_ * reg_.jog_voltage_v;
    }
    // Whoever drove the valve this period, the controller's estimate follows what it was given.
    if (controller_ != nullptr && !out.regulating) controller_->follow(u, ci);
    // Off target: the pressure (through a 0.1 s lag, against the pump ripple) stays too far from
    // a set-point the controller is working on.
    const double lag = 1.0 - std::exp(-in.dt_s / 0.1);
    off_filt_bar_ = off_filt_bar_ < 0.0 ? bar : off_filt_bar_ + lag * (bar - off_filt_bar_);
    const double sp_bar = out.setpoint_pa * 1e-5;
    const double off = sp_bar > 0.0 ? std::abs(off_filt_bar_ - sp_bar) / sp_bar * 100.0 : 0.0;
    if (out.regulating && safe_.off_target_s > 0.0 && off > safe_.off_target_pct) {
        if (off_since_s_ < 0.0) off_since_s_ = t;
        if (t - off_since_s_ >= safe_.off_target_s) raise(Alarm::off_target, true, t);
    } else {
        off_since_s_ = -1.0;
        // Cleared once back within half the band, or when not regulating.
        if (!out.regulating || off < 0.5 * safe_.off_target_pct) raise(Alarm::off_target, false, t);
    }
    was_regulating_ = out.regulating;
    last_voltage_ = u;
    out.voltage_v = u;

    // What goes on the ground: from the measured pressure, the open nozzles and the speed.
    if (sw.nozzles > 0 && signal) {
        const double p_bar = std::max(0.0, in.pressure_pa * 1e-5);
        const double q_lpm =
            nozzle_.flow_lpm * std::pow(p_bar / nozzle_.pressure_bar, nozzle_.exponent);
        volume_l_ += sw.nozzles * q_lpm * in.dt_s / 60.0;
        if (in.speed_valid && in.speed_kmh > 0.0) {
            area_m2_ += in.speed_kmh / 3.6 * sw.nozzles * nozzle_.spacing_m * in.dt_s;
            out.actual_rate_lha = rate::rate_for_pressure_lha(nozzle_, p_bar, in.speed_kmh);
        }
    }
    out.area_ha = area_m2_ * 1e-4;
    out.volume_l = volume_l_;
    return out;
}

}  // namespace sprayd::control

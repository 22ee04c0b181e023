#include "control/sprayd_controller.hpp"

#include <algorithm>
#include <cmath>

#include "model/reduced_model.hpp"

namespace sprayd::control {

void read_sprayd_params(config::TableReader& t, SpraydParams& p) {
    t.number("hydraulic_lag_s", p.hydraulic_lag_s, 0.0, 1.0, "s");
    t.number("window_s", p.window_s, 0.001, 0.5, "s");
    t.number("ripple_min_s", p.ripple_min_s, 0.002, 0.5, "s");
    t.number("ripple_max_s", p.ripple_max_s, 0.004, 0.5, "s");
    t.number("motor_lag_s", p.motor_lag_s, 0.0, 0.1, "s");
    t.number("kp_v_per_deg", p.kp_v_per_deg, 1.0, 10000.0, "V/deg");
    t.number("tolerance_pct", p.tolerance_pct, 0.0, 10.0, "% of the set-point");
    t.number("restart_pct", p.restart_pct, 0.0, 20.0, "% of the set-point");
    t.number("band_scale_max", p.band_scale_max, 1.0, 10.0);
    t.number("bias_rate_rest", p.bias_rate_rest, 0.0, 500.0, "1/s");
    t.number("bias_rate_moving", p.bias_rate_moving, 0.0, 500.0, "1/s");
    t.number("bias_rate_ramp", p.bias_rate_ramp, 0.0, 500.0, "1/s");
    t.number("in_flight_deg", p.in_flight_deg, 0.0, 5.0, "deg");
    t.number("section_holdoff_s", p.section_holdoff_s, 0.0, 5.0, "s");
    t.number("speed_learning", p.speed_learning, 0.0, 1.0);
    t.number("learn_min_deg", p.learn_min_deg, 0.0, 10.0, "deg");
    t.number("speed_scale_min", p.speed_scale_min, 0.05, 1.0);
    t.number("speed_scale_max", p.speed_scale_max, 1.0, 10.0);
    t.number("deadzone_scale_min", p.deadzone_scale_min, 0.0, 1.0);
    t.number("deadzone_scale_max", p.deadzone_scale_max, 1.0, 20.0);
    t.number("stall_margin_s", p.stall_margin_s, 0.0, 2.0, "s");
    t.number("creep_ratio", p.creep_ratio, 0.0, 1.0);
    t.number("creep_drive_v", p.creep_drive_v, 0.0, 14.0, "V");
    t.number("creep_window_s", p.creep_window_s, 0.01, 5.0, "s");
    t.number("landing_gain_max", p.landing_gain_max, 1.0, 10.0);
    t.number("idle_guard_s", p.idle_guard_s, 0.1, 60.0, "s");
    t.number("first_move_ratio", p.first_move_ratio, 1.0, 10.0);
    t.number("first_move_limit_bar", p.first_move_limit_bar, 0.5, 20.0, "bar");
    t.number("first_move_km_max_deg_per_vs", p.first_move_km_max_deg_per_vs, 0.0, 100.0,
             "deg/(V s)");
    t.number("beyond_seen_ratio", p.beyond_seen_ratio, 1.0, 10.0);
    t.number("ripple_margin", p.ripple_margin, 0.0, 10.0);
    t.number("ripple_forget_s", p.ripple_forget_s, 0.1, 1000.0, "s");
    t.number("u_max_v", p.u_max_v, 1.0, 48.0, "V");
    t.number("setpoint_lead", p.setpoint_lead, 0.0, 2.0);
    t.number("ramp_max_bar_s", p.ramp_max_bar_s, 0.0, 100.0, "bar/s");
    t.number("ramp_filter_s", p.ramp_filter_s, 0.001, 1.0, "s");
    t.number("delay_learning", p.delay_learning, 0.0, 1.0);
    t.number("delay_min_s", p.delay_min_s, 0.0, 2.0, "s");
    t.number("delay_max_s", p.delay_max_s, 0.0, 2.0, "s");
    t.number("lag_learning", p.lag_learning, 0.0, 1.0);
    t.number("lag_min_s", p.lag_min_s, 0.0, 2.0, "s");
    t.number("lag_max_s", p.lag_max_s, 0.0, 2.0, "s");
    t.number("in_flight_share", p.in_flight_share, 0.0, 0.5);
    if (p.lag_max_s < p.lag_min_s)
        t.problem("lag_max_s", "is " + config::format_number(p.lag_max_s) +
                                   "; must be at least lag_min_s (" +
                                   config::format_number(p.lag_min_s) + ")");
    t.number("valve_min_deg", p.valve_min_deg, -180.0, 180.0, "deg");
    t.number("valve_max_deg", p.valve_max_deg, -180.0, 180.0, "deg");
    if (p.valve_max_deg <= p.valve_min_deg)
        t.problem("valve_max_deg", "is " + config::format_number(p.valve_max_deg) +
                                       "; must be more than valve_min_deg (" +
                                       config::format_number(p.valve_min_deg) + ")");
    if (p.restart_pct < p.tolerance_pct)
        t.problem("restart_pct", "is " + config::format_number(p.restart_pct) +
                                     "; must be at least tolerance_pct (" +
                                     config::format_number(p.tolerance_pct) + ")");
    if (p.delay_max_s < p.delay_min_s)
        t.problem("delay_max_s", "is " + config::format_number(p.delay_max_s) +
                                     "; must be at least delay_min_s (" +
                                     config::format_number(p.delay_min_s) + ")");
    if (p.ripple_max_s <= p.ripple_min_s)
        t.problem("ripple_max_s", "is " + config::format_number(p.ripple_max_s) +
                                      "; must be more than ripple_min_s (" +
                                      config::format_number(p.ripple_min_s) + ")");
    t.finish();
}

namespace {
// Prior spread of what is learnt: the speed within a factor of about 2 of the model's, the stop
// voltage within about 2 V (the population of real valves, docs/CONTROL.md).
constexpr double kSpeedVar = 0.25;
constexpr double kStopVar = 4.0;
constexpr double kStallFloorPa = 0.3e5;
// A set-point moving slower than this (0.05 bar/s) is at rest: the faster bias of a ramp ends.
constexpr double kRampMinPaS = 5.0e3;
// The ripple above its mean is counted up to this share of the mean.
constexpr double kRippleRelMax = 0.5;
// The map (20) of any nozzles the population fits is within this of the design's: a bias
// beyond it is not the map's error.
constexpr double kBiasMaxDeg = 20.0;  // below this the map (20) is too flat to see a stall

// How much faster than the design's K_m (16) the first move up on an unmeasured valve is aimed
// for. The danger is an absolute one, the fastest valve that may be fitted
// (first_move_km_max_deg_per_vs); first_move_ratio is the most caution there is (a design that
// may be off by x0.5-2, Table II's), and beyond_seen_ratio the least (a design that knows its
// valve: a commissioning's K_m). A design that knows its valve is fast is no more cautious than
// one that does not know it: with Table II's K_m a fast valve's first move goes as far.
double first_caution(const SpraydParams& p) {
    const double km = p.design.km_deg_per_vs;
    if (p.first_move_km_max_deg_per_vs <= 0.0 || km <= 0.0) return p.first_move_ratio;
    return std::clamp(p.first_move_km_max_deg_per_vs / km,
                      std::min(p.beyond_seen_ratio, p.first_move_ratio), p.first_move_ratio);
}
}  // namespace

SpraydController::SpraydController(const SpraydParams& p, double dt_s)
    : p_(p),
      dt_s_(dt_s),
      delay_(p.design.delay_closing_s, p.design.delay_opening_s, p.design.delay_slew, dt_s),
      ripple_(p.ripple_min_s, p.ripple_max_s, p.window_s, dt_s) {
    window_ = ripple_.period_samples();
    const std::size_t n = std::max(ripple_.max_samples(), window_) + 1;
    ring_meas_.assign(n, 0.0);
    ring_model_.assign(n, 0.0);
    set_lag(p.hydraulic_lag_s);
    motor_gain_ = p.motor_lag_s > 0.0 ? 1.0 - std::exp(-dt_s / p.motor_lag_s) : 1.0;
    for (auto& s : side_) {
        s.speed_scale = 1.0;
        s.stop_v = p.design.c0_v;
        s.start_v = p.design.c1_v;
        s.cov = {kSpeedVar, 0.0, kStopVar};
    }
    caution_base_ = first_caution(p);
    caution_ratio_ = caution_base_;
    delay_s_ = {p.design.delay_closing_s, p.design.delay_opening_s};
    start_at(model::angle_of_pressure(p_.design, 2.0e5));
    tracked_ = false;  // a guess, not a seat on the boom
}

model::ReducedParams SpraydController::map_for(int open, int total) const {
    // Table II holds with every nozzle open; R_n scales with total/open, and with it alpha,
    // beta and gamma - (beta/alpha) (Table I).
    model::ReducedParams r = p_.design;
    if (total <= 0 || open <= 0 || open == total) return r;
    const double k = static_cast<double>(total) / static_cast<double>(open);
    const double cb = r.beta / r.alpha;  // c_return / b_return, independent of the nozzles
    r.alpha *= k;
    r.beta *= k;
    r.gamma_deg = (p_.design.gamma_deg - cb) * k + cb;
    return r;
}

void SpraydController::push_rings(double meas, double model) {
    const std::size_t n = ring_meas_.size();
    const std::size_t old = (ring_pos_ + n - window_) % n;  // leaves the window now
    sum_meas_ += meas - ring_meas_[old];
    sum_model_ += model - ring_model_[old];
    ring_meas_[ring_pos_] = meas;
    ring_model_[ring_pos_] = model;
    ring_pos_ = (ring_pos_ + 1) % n;
    // A new ripple period: the sums over the new window, from the ring (bounded work, rare).
    const std::size_t w = ripple_.period_samples();
    if (w != window_) {
        window_ = std::min(w, n - 1);
        sum_meas_ = sum_model_ = 0.0;
        for (std::size_t i = 1; i <= window_; ++i) {
            sum_meas_ += ring_meas_[(ring_pos_ + n - i) % n];
            sum_model_ += ring_model_[(ring_pos_ + n - i) % n];
        }
    }
}

double SpraydController::mean_meas() const {
    return sum_meas_ / static_cast<double>(window_);
}
double SpraydController::mean_seen() const {
    return sum_model_ / static_cast<double>(window_);
}

void SpraydController::start_at(double angle_deg) {
    // The valve's learnt quantities and the bias survive; the run's state does not. The
    // prediction starts where the measurement puts the valve.
    xhat_ = angle_deg - bias_;
    vel_ = 0.0;
    seen_ = xhat_;
    x_d_ = angle_deg;
    aim_ = angle_deg;
    delay_.reset(t_s_, xhat_);
    std::fill(ring_meas_.begin(), ring_meas_.end(), angle_deg);
    std::fill(ring_model_.begin(), ring_model_.end(), xhat_);
    sum_meas_ = angle_deg * static_cast<double>(window_);
    sum_model_ = xhat_ * static_cast<double>(window_);
    ring_pos_ = 0;
    ripple_.clear();
    holdoff_s_ = 0.0;
    tracked_ = true;
    rings_stale_ = false;
    restart_run();
}

void SpraydController::restart_run() {
    last_sp_pa_ = -1.0;
    sp_rate_pa_s_ = 0.0;
    x_d_ = xhat_ + bias_;
    aim_ = x_d_;
    moving_ = false;
    quiet_s_ = 0.0;
    idle_s_ = 0.0;
    trusted_ = false;
    untrusted_s_ = 0.0;
    move_pending_ = false;
    stall_side_ = -1;
    creep_.side = -1;
    last_correction_side_ = -1;
}

void SpraydController::reset(double pressure_pa) {
    if (move_pending_ && move_time_s_[0] > 0.0 && move_peak_pa_ >= p_.first_move_limit_bar * 1e5) {
        // A move up that passed the limit was cut short from outside (overpressure drove the
        // valve open and the supervisor reset the controller): the valve may be faster than
        // that move assumed. The next first move up is cautious again, and more so each time
        // (bounded). A reset after a move that stayed under the limit (a mode change, a pause,
        // a new run on the same valve) keeps what was learnt.
        side_[0].moves = 0;
        caution_ratio_ = std::min(4.0 * caution_base_, 2.0 * caution_ratio_);
    }
    // The first update() seats the prediction on the boom, or goes on from the one that
    // followed the valve (follow()).
    (void)pressure_pa;
    needs_init_ = true;
}

bool SpraydController::continuous(const ControlInput& in) {
    const double gap = in.t_s - last_in_t_s_;
    const bool c = in.t_s >= 0.0 && last_in_t_s_ >= 0.0 && gap > 0.0 && gap <= 1.5 * in.dt_s;
    last_in_t_s_ = in.t_s;
    return c;
}

void SpraydController::track_nozzles(int nozzles_open) {
    if (nozzles_open != last_nozzles_) {
        if (last_nozzles_ >= 0) holdoff_s_ = p_.section_holdoff_s;
        last_nozzles_ = nozzles_open;
    }
}

void SpraydController::refill_meas(double angle_deg) {
    std::fill(ring_meas_.begin(), ring_meas_.end(), angle_deg);
    sum_meas_ = angle_deg * static_cast<double>(window_);
    ripple_.clear();
    rings_stale_ = false;
}

void SpraydController::reseat() {
    // The valve is where the boom shows it: the prediction of a move that did not happen goes.
    xhat_ = mean_meas() - bias_;
    vel_ = 0.0;
    seen_ = xhat_;
    delay_.reset(t_s_, xhat_);
    std::fill(ring_model_.begin(), ring_model_.end(), xhat_);
    sum_model_ = xhat_ * static_cast<double>(window_);
}

void SpraydController::begin_move(int nozzles_open) {
    move_pending_ = true;
    move_from_deg_ = xhat_;
    move_bias_deg_ = bias_;
    move_nozzles_ = nozzles_open;
    move_volt_s_ = {0.0, 0.0};
    move_time_s_ = {0.0, 0.0};
    move_meas_from_ = mean_meas();
    move_seen_from_ = mean_seen();
    move_area_meas_ = move_area_seen_ = 0.0;
    move_followed_ = false;
    move_peak_pa_ = 0.0;
}

void SpraydController::raise_start(int side) {
    ValveSide& sd = side_[static_cast<std::size_t>(side)];
    const double cap = std::min(p_.u_max_v - 1.0, p_.deadzone_scale_max * p_.design.c1_v);
    // From the start voltage, not from the largest drive: a drive starts at start_v + k_p |e|,
    // far above start_v, and a slow boom can make a move that happened look like a stall.
    sd.start_v = std::min(cap, sd.start_v * 1.5 + 0.3);
    ++sd.stalls;
}

double SpraydController::update(const ControlInput& in) {
    // The period just held: longer than one after missed periods (the plant moved on).
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    if (!continuous(in)) tracked_ = false;
    track_nozzles(in.nozzles_open);
    if (in.nozzles_total > 0 && in.nozzles_open == 0) {
        // No nozzle open: there is no boom pressure to regulate; hold the valve.
        rings_stale_ = true;
        return 0.0;
    }
    const model::ReducedParams map = map_for(in.nozzles_open, in.nozzles_total);
    if (needs_init_) {
        // The first period after reset(): go on from the prediction that followed the valve
        // in every period since it was last seated (the supervisor drove it open, the
        // operator jogged it: follow()), else start it on the measurement, read through the
        // map of the nozzles that are open now.
        const double x_m = model::angle_of_pressure(map, in.pressure_pa);
        if (tracked_) {
            if (rings_stale_) refill_meas(x_m);
            restart_run();
        } else {
            start_at(x_m);
        }
        target_acted_ = model::angle_of_pressure(map, in.setpoint_pa);
        needs_init_ = false;
    }
    x_d_ = model::angle_of_pressure(map, led_setpoint_pa(in.setpoint_pa, dt));  // (23), live map
    const Observation ob = observe(in, map, dt);
    const double x_meas = ob.x_meas;
    const double x_seen = ob.x_seen;
    const bool settled = ob.settled;
    const double innovation = ob.innovation;

    // The bands are set in pressure and turned into angle by the local slope of (20).
    const double den = x_d_ + map.gamma_deg;
    const double dsqrtp_dx = den > 0.0 ? (map.alpha * map.gamma_deg - map.beta) / (den * den) : 0.0;
    const double dp_dx = 2.0 * std::sqrt(std::max(in.setpoint_pa, 0.0)) * dsqrtp_dx;  // Pa/deg
    const double pa_per_pct = 0.01 * std::max(in.setpoint_pa, 0.2e5);
    const double deg_per_pct = dp_dx > 0.0 ? pa_per_pct / dp_dx : 0.0;
    const double tol = p_.tolerance_pct * deg_per_pct * band_scale_;
    const double restart = p_.restart_pct * deg_per_pct * band_scale_;
    // The bias has learnt the boom once the innovation has stayed small for a while.
    quiet_s_ = settled && std::abs(innovation) < tol ? quiet_s_ + dt : 0.0;
    // The highest the boom has been at rest (a ripple mean, read through the live map).
    if (quiet_s_ >= quiet_needed_s_)
        seen_max_pa_ =
            std::max(seen_max_pa_, std::pow(model::sqrt_pressure_of_angle(map, x_meas), 2));
    if (quiet_s_ >= quiet_needed_s_) {
        trusted_ = true;
        learn_move();
    }
    // A boom that never looks quiet (noise x5 at 0.8 bar is as large as the stop band) is
    // trusted once the bias has learnt at rest for idle_guard_s: 40 1/s has long converged.
    untrusted_s_ = trusted_ || !settled ? 0.0 : untrusted_s_ + dt;
    if (untrusted_s_ >= p_.idle_guard_s) trusted_ = true;
    if (!trusted_) {
        // Just started (perhaps on a transient: sections opening as regulation begins): hold
        // the valve until the bias has learnt where the boom says it is.
        target_acted_ = x_d_;
        advance(0.0, dt);
        return 0.0;
    }
    // Near 0 bar the map is flat: the boom shows no move there, stalled or not.
    // (Where the boom reads: a prediction below the floor is no reason not to watch.)
    x_floor_ = model::angle_of_pressure(map, kStallFloorPa);
    // Back above it during the same drive, the watch starts again from there: a drive that took
    // the boom under the floor and back (a ramp down that overshot) held 4.8 V under the
    // breakaway for 8 s, unwatched.
    if (x_meas < x_floor_)
        stall_side_ = -1;
    else if (stall_side_ == -1 && moving_)
        stall_side_ = -2;
    check_stall(x_meas, x_seen, 0.5 * p_.restart_pct * deg_per_pct);
    watch_onset(x_meas, x_seen);
    idle_s_ = moving_ ? 0.0 : idle_s_ + dt;

    const double x_now = xhat_ + bias_;
    if (!moving_ && std::abs(x_d_ - x_now) > restart) {
        // A new target (set-point, or the map of other nozzles) is acted on at once. An error
        // that the bias has revealed is acted on only once the bias has finished learning it:
        // half-learnt, it would send the valve on a staircase of small moves.
        const bool new_target = std::abs(x_d_ - target_acted_) > restart;
        // The boom may never look quiet (noise, a reading near 0 bar where the map (20) is flat):
        // an error beyond the band is then acted on after idle_guard_s whatever the bias says.
        if (new_target || quiet_s_ >= quiet_needed_s_ || idle_s_ >= p_.idle_guard_s) {
            // Past the guard the valve has long been at rest: the last move teaches as well.
            if (idle_s_ >= p_.idle_guard_s) learn_move();
            const int s = side_of(x_d_ - x_now);
            if (!new_target) {
                // Corrections that alternate in direction hunt: the valve cannot be placed
                // inside the band. Widen it (bounded) until one correction lands.
                // One reversal is a correction of a correction; two in a row are hunting.
                alternations_ = last_correction_side_ >= 0 && last_correction_side_ != s
                                    ? alternations_ + 1
                                    : 0;
                if (alternations_ >= 2)
                    band_scale_ = std::min(p_.band_scale_max, band_scale_ * 1.4);
                last_correction_side_ = s;
            } else {
                last_correction_side_ = -1;
                alternations_ = 0;
            }
            moving_ = true;
            aim_ = new_target ? x_d_ : landing_aim(s, x_now, in, restart);
            // First move up on a valve not yet measured: aimed so that a valve caution_ratio_
            // (first_caution(), more after an overpressure) times faster than predicted stops
            // under the limit. A measured valve moving up past the highest pressure it has shown
            // at rest: the learnt speed and bias hold where they were learnt, but the map (20)
            // of nozzles that are not the design's is steeper further up; aimed likewise as if
            // the valve were beyond_seen_ratio times faster than learnt.
            const bool unmeasured = side_[0].moves == 0;
            if (s == 0 && (unmeasured || in.setpoint_pa > 1.05 * seen_max_pa_)) {
                const double ratio = unmeasured ? caution_ratio_ : p_.beyond_seen_ratio;
                const double x_lim = model::angle_of_pressure(
                    map, p_.first_move_limit_bar * 1e5 / (1.0 + p_.ripple_margin * ripple_rel_));
                const double room = (x_lim - x_now) / ratio;
                if (x_now + ratio * (x_d_ - x_now) > x_lim)
                    aim_ = x_now + std::min(aim_ - x_now,
                                            std::max(room, std::min(2.0 * restart, x_d_ - x_now)));
            }
            if (!move_pending_) {
                begin_move(in.nozzles_open);
                move_correction_ = !new_target;
                move_setpoint_pa_ = in.setpoint_pa;
                if (settled) arm_onset(s, std::abs(aim_ - x_now));
            } else if (new_target)
                move_followed_ = true;  // one pending move over several targets: a ramp
            // Armed: advance() starts the watch on the first drive. A watch of this direction
            // that the boom has not answered yet goes on: small drives (a slow ramp) add up.
            if (stall_side_ != s) stall_side_ = -2;
            target_acted_ = x_d_;
        }
    }
    if (moving_ && std::abs(x_d_ - target_acted_) > restart) {
        // The target moved on during the move (a ramp, a section): follow it, unless this is a
        // cautious first move that has not been measured yet.
        const bool cautious = aim_ != target_acted_;
        move_followed_ = true;
        target_acted_ = x_d_;
        if (!cautious) aim_ = x_d_;
    }
    const double e = aim_ - (xhat_ + bias_);
    if (std::abs(e) < tol) moving_ = false;
    double u = 0.0;
    if (moving_) {
        const ValveSide& sd = side_[static_cast<std::size_t>(side_of(e))];
        const double mag = std::min(sd.start_v + p_.kp_v_per_deg * std::abs(e), p_.u_max_v);
        // The last push: stop where the predicted valve lands closest to the aim, counting the
        // coast of the motor after the cut.
        const double step =
            dt * sd.speed_scale * p_.design.km_deg_per_vs * std::max(0.0, mag - sd.stop_v);
        const double coast = std::abs(vel_) * p_.motor_lag_s;
        if (coast + 0.5 * step >= std::abs(e)) {
            moving_ = false;
        } else {
            u = e > 0.0 ? mag : -mag;
        }
    }
    watch_creep(u, x_meas, x_seen, restart, dt);
    advance(u, dt);
    return u;
}

void SpraydController::learn_landing(ValveSide& sd, double predicted_deg, double travel_deg,
                                     double dir) {
    // A correction lands only if (16) and the map (20) are right to a few per cent of a travel
    // that is itself a few per cent of the set-point. Where the nozzles fitted are not the
    // design's, the map's slope is wrong by a different factor at every pressure, and the least
    // squares, fitting one speed and one stop voltage to moves at every pressure, cannot follow
    // it: on a fast valve on small nozzles every correction went twice as far as predicted and
    // hunted. What the last correction at this set-point went beyond its prediction is kept
    // (at least 1, at most landing_gain_max), and the next correction there aimed that much
    // shorter.
    if (dir * predicted_deg < p_.learn_min_deg || dir * travel_deg <= 0.0) return;
    sd.landing_gain = std::clamp(travel_deg / predicted_deg, 1.0, p_.landing_gain_max);
    sd.landing_at_pa = move_setpoint_pa_;
    sd.landing_nozzles = move_nozzles_;
}

double SpraydController::landing_aim(int side, double x_now, const ControlInput& in,
                                     double restart) const {
    // A correction (no new target) at the set-point and nozzles of the last correction of this
    // side, on a set-point at rest: aimed 1/landing_gain of the way, never shorter than the
    // restart band (a correction that stops at once would leave the error where it is).
    const ValveSide& sd = side_[static_cast<std::size_t>(side)];
    const double e = x_d_ - x_now;
    if (sd.landing_gain <= 1.0 || sd.landing_nozzles != in.nozzles_open ||
        std::abs(in.setpoint_pa - sd.landing_at_pa) > 0.02 * in.setpoint_pa ||
        std::abs(sp_rate_pa_s_) > kRampMinPaS)
        return x_d_;
    const double short_deg =
        std::max(std::abs(e) / sd.landing_gain, std::min(std::abs(e), restart));
    return x_now + (e > 0.0 ? short_deg : -short_deg);
}

void SpraydController::restart_creep(int side) {
    creep_.side = side;
    creep_.meas_from = mean_meas();
    creep_.seen_from = mean_seen();
    creep_.volt_s = creep_.time_s = 0.0;
}

void SpraydController::watch_creep(double u, double x_meas, double x_seen, double band_deg,
                                   double dt) {
    // A weak drive near the target (the law's output within creep_drive_v of the start voltage)
    // that goes on: once the boom shows this drive alone (one mount delay and three lags after it
    // began), the boom's travel over each window against the predicted seen travel is the
    // valve's speed at this drive against (16)'s. Much slower is a creep: the valve's stop voltage
    // is above the one learnt. By (16), K_m s (u - c0') = r K_m s (u - c0) at the share r shown:
    // c0' = u - r (u - c0), between the stop voltage learnt and the drive itself (bounded). The
    // prediction then moves as the boom shows, so the law sees the error the boom shows and
    // drives harder; what the prediction ran ahead meanwhile goes into the bias at once.
    const int s = u != 0.0 ? side_of(u) : -1;
    if (p_.creep_ratio <= 0.0 || s < 0 || holdoff_s_ > 0.0 || x_meas < x_floor_) {
        creep_.side = -1;
        return;
    }
    ValveSide& sd = side_[static_cast<std::size_t>(s)];
    if (std::abs(u) > sd.start_v + p_.creep_drive_v) {
        creep_.side = -1;
        return;
    }
    if (s != creep_.side) {
        restart_creep(s);
        creep_.t_begin_s = t_s_;
        return;
    }
    if (t_s_ - creep_.t_begin_s < delay_s_[static_cast<std::size_t>(s)] + 3.0 * lag_s_) {
        restart_creep(s);  // the boom still shows what came before this drive
        return;
    }
    creep_.volt_s += std::abs(u) * dt;
    creep_.time_s += dt;
    if (creep_.time_s < p_.creep_window_s) return;
    const double dir = s == 0 ? 1.0 : -1.0;
    const double seen_deg = dir * (x_seen - creep_.seen_from);
    const double meas_deg = dir * (x_meas - creep_.meas_from);
    const double u_mean_v = creep_.volt_s / creep_.time_s;
    restart_creep(s);
    if (seen_deg <= 0.5 * band_deg) return;  // too little predicted to judge
    if (meas_deg < p_.creep_ratio * seen_deg) {
        const double r = std::clamp(meas_deg / seen_deg, 0.0, 1.0);
        const double cap = std::min(p_.u_max_v - 1.0, p_.deadzone_scale_max * p_.design.c1_v);
        sd.stop_v = std::clamp(u_mean_v - r * (u_mean_v - sd.stop_v), sd.stop_v, cap);
        sd.start_v = std::max(sd.start_v, sd.stop_v);
        ++sd.creeps;
    }
    const double innovation = x_meas - (x_seen + bias_);
    if (std::abs(innovation) > band_deg)
        bias_ = std::clamp(bias_ + innovation, -kBiasMaxDeg, kBiasMaxDeg);
}

void SpraydController::set_lag(double lag_s) {
    lag_s_ = lag_s;
    lag_gain_ = lag_s > 0.0 ? 1.0 - std::exp(-dt_s_ / lag_s) : 1.0;
    quiet_needed_s_ = p_.window_s + 2.0 * lag_s;
}

void SpraydController::learn_lag(double travel_meas_deg, double travel_pred_deg) {
    // A first-order lag T behind a move of travel D leaves an area T D between what enters it
    // and what comes out. The prediction's seen angle and the boom both went from rest to rest
    // through the same ripple mean: per unit of travel, the boom's area short of the prediction's
    // is the lag the boom has beyond the model's (the delays are learnt apart, from the onset).
    if (p_.lag_learning <= 0.0) return;
    if (std::abs(travel_meas_deg) < 0.1 || std::abs(travel_pred_deg) < 0.1 ||
        travel_meas_deg * travel_pred_deg <= 0.0)
        return;
    const double t_obs =
        lag_s_ + move_area_seen_ / travel_pred_deg - move_area_meas_ / travel_meas_deg;
    set_lag(std::clamp(lag_s_ + p_.lag_learning * (t_obs - lag_s_), p_.lag_min_s, p_.lag_max_s));
}

void SpraydController::arm_onset(int side, double travel_deg) {
    // A move from rest: the time at which the boom shows a fifth of it, against the time at
    // which the prediction says it does, is the error of this direction's delay (plus a little
    // of the hydraulic lag's). Only moves that stand well out of the ripple mean's noise.
    onset_.armed = p_.delay_learning > 0.0 && travel_deg > 0.05;
    onset_.side = side;
    onset_.nozzles = last_nozzles_;
    onset_.thresh_deg = 0.2 * travel_deg;
    onset_.seen_from = mean_seen();
    onset_.meas_from = mean_meas();
    onset_.t_begin_s = t_s_;
    onset_.t_seen_s = onset_.t_meas_s = -1.0;
}

void SpraydController::watch_onset(double x_meas, double x_seen) {
    if (!onset_.armed) return;
    if (onset_.nozzles != last_nozzles_ || t_s_ - onset_.t_begin_s > 1.5) {
        onset_.armed = false;  // the map changed, or the boom never showed it: nothing to time
        return;
    }
    const double dir = onset_.side == 0 ? 1.0 : -1.0;
    if (onset_.t_seen_s < 0.0 && dir * (x_seen - onset_.seen_from) > onset_.thresh_deg)
        onset_.t_seen_s = t_s_;
    if (onset_.t_meas_s < 0.0 && dir * (x_meas - onset_.meas_from) > onset_.thresh_deg)
        onset_.t_meas_s = t_s_;
    if (onset_.t_seen_s < 0.0 || onset_.t_meas_s < 0.0) return;
    onset_.armed = false;
    const auto i = static_cast<std::size_t>(onset_.side);
    const double err_s = onset_.t_meas_s - onset_.t_seen_s;
    delay_s_[i] =
        std::clamp(delay_s_[i] + p_.delay_learning * err_s, p_.delay_min_s, p_.delay_max_s);
    delay_.set_delays(delay_s_[0], delay_s_[1]);
}

SpraydController::Observation SpraydController::observe(const ControlInput& in,
                                                        const model::ReducedParams& map,
                                                        double dt) {
    ripple_.push(in.pressure_pa);
    if (move_pending_) move_peak_pa_ = std::max(move_peak_pa_, in.pressure_pa);
    push_rings(model::angle_of_pressure(map, in.pressure_pa), seen_);
    Observation ob;
    ob.x_meas = mean_meas();
    ob.x_seen = mean_seen();
    if (move_pending_) {
        move_area_meas_ += dt * (ob.x_meas - move_meas_from_);
        move_area_seen_ += dt * (ob.x_seen - move_seen_from_);
    }
    // Learn the bias from what the boom shows against what the prediction says it shows.
    if (holdoff_s_ > 0.0) {
        holdoff_s_ -= dt;
        return ob;
    }
    // Fast once the boom shows (nearly) all of the predicted motion, slow while some of it is
    // still in the delay or the lag.
    // Or once only a small share of the move is still on its way, where the boom has shown
    // most of it and no stall watch is waiting for it: a drive that did not move the valve
    // must not be learnt into the bias at the fast rate.
    const double travel = move_pending_ ? xhat_ - move_from_deg_ : 0.0;
    const bool shown =
        stall_side_ < 0 && std::abs(ob.x_meas - move_meas_from_) > 0.5 * std::abs(travel);
    const double in_flight = shown
                                 ? std::max(p_.in_flight_deg, p_.in_flight_share * std::abs(travel))
                                 : p_.in_flight_deg;
    ob.settled = std::abs(xhat_ - ob.x_seen) < in_flight;
    track_ripple(in.pressure_pa, map, ob, dt);
    // Following a moving set-point the motion never ends, and a prediction of many small drives
    // near the breakaway drifts from the valve: the in-flight rate is higher there.
    const bool ramp = move_pending_ && move_followed_ && std::abs(sp_rate_pa_s_) > kRampMinPaS &&
                      side_[0].moves > 0 && side_[1].moves > 0;
    const double moving_rate = ramp ? p_.bias_rate_ramp : p_.bias_rate_moving;
    const double rate = ob.settled ? p_.bias_rate_rest : moving_rate;
    ob.innovation = ob.x_meas - (ob.x_seen + bias_);
    bias_ = std::clamp(bias_ + std::min(1.0, dt * rate) * ob.innovation, -kBiasMaxDeg, kBiasMaxDeg);
    return ob;
}

void SpraydController::track_ripple(double pressure_pa, const model::ReducedParams& map,
                                    const Observation& ob, double dt) {
    // How far the boom's pressure rises above its ripple mean, as a share of the mean, where
    // the valve is at rest and the boom reads: the pump's ripple and the noise, which the
    // supervisor's overpressure limit sees and the mean does not. The largest excursion, forgotten
    // over ripple_forget_s.
    ripple_rel_ -= std::min(1.0, dt / p_.ripple_forget_s) * ripple_rel_;
    if (!ob.settled || move_pending_) return;
    const double sq = std::max(0.0, model::sqrt_pressure_of_angle(map, ob.x_meas));
    const double mean_pa = sq * sq;
    if (mean_pa < kStallFloorPa) return;
    ripple_rel_ = std::clamp((pressure_pa - mean_pa) / mean_pa, ripple_rel_, kRippleRelMax);
}

double SpraydController::led_setpoint_pa(double setpoint_pa, double dt) {
    // A moving set-point (rate mode following the speed, a ramp): the boom shows the valve one
    // mount delay and one hydraulic lag late, so a target that moves at p_d' is aimed
    // p_d' (h_i + T_lag) ahead, through the map (20) like the set-point itself: feed-forward of
    // the reference, no feedback. A jump faster than ramp_max_bar_s is a step: no lead.
    const double dsp = setpoint_pa - last_sp_pa_;
    if (last_sp_pa_ < 0.0 || std::abs(dsp) > p_.ramp_max_bar_s * 1e5 * dt)
        sp_rate_pa_s_ = 0.0;
    else
        sp_rate_pa_s_ += std::min(1.0, dt / p_.ramp_filter_s) * (dsp / dt - sp_rate_pa_s_);
    last_sp_pa_ = setpoint_pa;
    const double h = sp_rate_pa_s_ > 0.0 ? delay_s_[0] : delay_s_[1];
    const double lead_s = p_.setpoint_lead * (h + lag_s_);
    return std::max(0.0, setpoint_pa + lead_s * sp_rate_pa_s_);
}

void SpraydController::follow(double voltage_v, const ControlInput& in) {
    // Not in charge this period: the prediction runs on the voltage the valve was given, and
    // the bias learns from the boom as in update() where the boom reads (nozzles open). With
    // the boom closed the pressure says nothing of the valve (the map (20) is of open nozzles):
    // the prediction alone goes on. Nothing is learnt of the valve's sides: a drive from
    // outside is not a move this controller aimed.
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    if (!continuous(in)) tracked_ = false;
    track_nozzles(in.nozzles_open);
    if (in.nozzles_total <= 0 || in.nozzles_open > 0) {
        const model::ReducedParams map = map_for(in.nozzles_open, in.nozzles_total);
        const double x_m = model::angle_of_pressure(map, in.pressure_pa);
        if (!tracked_)
            start_at(x_m);
        else if (rings_stale_)
            refill_meas(x_m);
        (void)observe(in, map, dt);
    } else {
        rings_stale_ = true;
    }
    stall_side_ = -1;  // no stall watch on a drive from outside
    advance(voltage_v, dt, true);
}

void SpraydController::check_stall(double x_meas, double x_seen, double thresh_deg) {
    // A drive whose predicted motion the boom should show by now but does not: the valve did not
    // start (its start voltage is above the drive), or stopped (its stop voltage is). The
    // predicted motion never happened, so it is taken back (the prediction and the bias as
    // they were before the drive) instead of being learnt into the bias, and the drive is
    // raised. Watched until the boom shows the drive, also after the drive has ended.
    if (stall_side_ < 0) return;
    const double dir = stall_side_ == 0 ? 1.0 : -1.0;
    const double seen_move = dir * (x_seen - stall_seen_from_);
    if (stall_seen_at_s_ < 0.0) {
        if (seen_move > thresh_deg) stall_seen_at_s_ = t_s_;
        return;
    }
    const double meas_move = dir * (x_meas - stall_meas_from_);
    if (meas_move > 0.25 * thresh_deg) {
        stall_side_ = -2;  // the boom shows the drive: watch the rest of it afresh
        return;
    }
    if (t_s_ - stall_seen_at_s_ < p_.stall_margin_s) return;
    raise_start(stall_side_);
    onset_.armed = false;  // the valve did not start when driven: no onset to time
    bias_ = stall_bias_from_;
    reseat();
    begin_move(move_nozzles_);
    moving_ = true;  // the move is not done: the valve has not made it
    stall_side_ = -2;
}

void SpraydController::learn_move() {
    // The boom now shows the valve at rest: what the move really did is the predicted travel
    // plus what the bias had to learn. One move of one direction gives one equation
    //   travel = K_m (s U - s c0 T),  U = integral |u| dt, T = time driven,
    // linear in (s, s c0): recursive least squares with the prior of the model, then both
    // kept within their bounds. Moves at full voltage (long) and near the dead zone (short)
    // together tell the speed s from the stop voltage c0.
    if (!move_pending_ || moving_) return;
    move_pending_ = false;
    if (p_.speed_learning <= 0.0 || move_nozzles_ != last_nozzles_) return;
    if (move_time_s_[0] > 0.0 && move_time_s_[1] > 0.0) return;  // a reversal: not one side
    // A move that followed a moving target (a ramp) is many small drives, each starting near
    // the breakaway: (16)-(17) of one drive does not describe their sum. The stall watch
    // looks after them; the least squares learns from moves to one target.
    if (move_followed_) return;
    const std::size_t i = move_time_s_[0] > 0.0 ? 0 : 1;
    if (move_time_s_[i] <= 0.0) return;
    const double predicted = xhat_ - move_from_deg_;
    double travel = predicted + bias_ - move_bias_deg_;
    const double dir = i == 0 ? 1.0 : -1.0;
    // Near 0 bar the map (20) is flat: of a move that began or ended there the boom shows only
    // part, so what it shows is a lower bound of the travel. It teaches only when that bound is
    // beyond the predicted travel (the valve is at least that fast); else nothing.
    const bool censored = move_meas_from_ < x_floor_ || mean_meas() < x_floor_;
    if (censored) {
        const double bound = mean_meas() - move_meas_from_;
        if (dir * bound <= dir * predicted) return;
        travel = bound;
    }
    if (std::abs(predicted) < p_.learn_min_deg && std::abs(travel) < p_.learn_min_deg) return;
    if (!censored) learn_lag(mean_meas() - move_meas_from_, mean_seen() - move_seen_from_);
    ValveSide& sd = side_[i];
    if (dir * predicted > p_.learn_min_deg && dir * travel < 0.25 * dir * predicted) {
        // The boom shows less than a quarter of the predicted travel: the drive hardly broke the
        // valve away. That is a start voltage above the drive (a stall the watch missed: a
        // drive too small to stand out of the noise while it lasted), not a slow valve: raise
        // the drive, do not teach the least squares a speed from motion that did not happen.
        raise_start(static_cast<int>(i));
        return;
    }
    const double km = p_.design.km_deg_per_vs;
    const double phi0 = km * move_volt_s_[i], phi1 = -km * move_time_s_[i];
    double th0 = sd.speed_scale, th1 = sd.speed_scale * sd.stop_v;
    const double model_before = phi0 * th0 + phi1 * th1;  // (16) of this move, as predicted
    auto& P = sd.cov;
    const double err = dir * travel - (phi0 * th0 + phi1 * th1);
    // Measurement noise: the ripple mean and the model's unmodelled lags, a share of the travel.
    const double r = std::pow(0.005 + 0.1 * std::abs(travel), 2);
    const double p0 = P[0] * phi0 + P[1] * phi1, p1 = P[1] * phi0 + P[2] * phi1;
    const double den = r + phi0 * p0 + phi1 * p1;
    const double g0 = p0 / den, g1 = p1 / den;
    th0 += p_.speed_learning * g0 * err;
    th1 += p_.speed_learning * g1 * err;
    P = {P[0] - g0 * p0, P[1] - g0 * p1, P[2] - g1 * p1};
    // A little process noise keeps it able to follow a valve that wears, and the covariance
    // never above its prior: bounded.
    P[0] = std::min(P[0] + 1e-3, kSpeedVar);
    P[2] = std::min(P[2] + 1e-2, kStopVar);
    P[1] = std::clamp(P[1], -std::sqrt(P[0] * P[2]), std::sqrt(P[0] * P[2]));
    sd.speed_scale = std::clamp(th0, p_.speed_scale_min, p_.speed_scale_max);
    const double cap = std::min(p_.u_max_v - 1.0, p_.deadzone_scale_max * p_.design.c1_v);
    sd.stop_v = std::clamp(th1 / sd.speed_scale, p_.deadzone_scale_min * p_.design.c0_v, cap);
    // A valve that keeps moving down to stop_v starts at least there.
    sd.start_v = std::clamp(std::max(sd.start_v, sd.stop_v), sd.stop_v, cap);
    // A move that went much further than predicted was driven well above the breakaway: a start
    // voltage raised by a stall that was not one comes back half way to the stop voltage.
    if (dir * travel > 1.5 * dir * predicted && dir * predicted > p_.learn_min_deg)
        sd.start_v = std::max(sd.stop_v, 0.5 * (sd.start_v + sd.stop_v));
    // The next correction here is predicted with what was just learnt: the share of this one's
    // travel that it would still have missed.
    const double model_after = phi0 * sd.speed_scale + phi1 * sd.speed_scale * sd.stop_v;
    if (move_correction_ && !censored && model_before > 0.0 && model_after > 0.0)
        learn_landing(sd, predicted * model_after / model_before, travel, dir);
    ++sd.moves;
    // One valve, one motor: until the other direction has moved, what this one learnt is the
    // best guess for it too (and the prior it will learn from).
    ValveSide& other = side_[1 - i];
    if (other.moves == 0) {
        other.speed_scale = sd.speed_scale;
        other.stop_v = sd.stop_v;
        other.start_v = std::max(other.start_v, sd.start_v);
        other.cov = sd.cov;
    }
}

void SpraydController::advance(double u, double dt, bool at_stops) {
    // The prediction under the voltage applied: (16)-(17) with what was learnt of this
    // direction, the mount's delay, the lag.
    double v = 0.0;
    if (u != 0.0) {
        const int s = side_of(u);
        const ValveSide& sd = side_[static_cast<std::size_t>(s)];
        const double mag = std::abs(u);
        v = mag > sd.stop_v ? sd.speed_scale * p_.design.km_deg_per_vs * (mag - sd.stop_v) : 0.0;
        if (u < 0.0) v = -v;
        const auto k = static_cast<std::size_t>(s);
        if (move_pending_ && v != 0.0) {
            move_volt_s_[k] += mag * dt;
            move_time_s_[k] += dt;
        }
        if (onset_.armed && onset_.side != s) onset_.armed = false;  // a reversal: not one onset
        if (stall_side_ == -2 || (stall_side_ >= 0 && stall_side_ != s)) {
            // A new drive to watch: from what the boom and the prediction show now.
            stall_side_ = s;
            stall_meas_from_ = mean_meas();
            stall_seen_from_ = mean_seen();
            stall_bias_from_ = bias_;
            stall_seen_at_s_ = -1.0;
        }
    }
    // The motor reaches the speed of (16) through its electrical and mechanical lags: a pulse of
    // a few periods moves the valve less than (16) says, and it coasts after the cut.
    vel_ += motor_gain_ * (v - vel_);
    if (u == 0.0 && std::abs(vel_) < 1e-3) vel_ = 0.0;
    xhat_ += dt * vel_;
    if (at_stops) {
        // Driven from outside, perhaps for long (a jog): the ball stops at its end stops.
        const double lo = p_.valve_min_deg - bias_, hi = p_.valve_max_deg - bias_;
        if (xhat_ < lo || xhat_ > hi) {
            xhat_ = std::clamp(xhat_, lo, hi);
            vel_ = 0.0;
        }
    }
    v = vel_;
    t_s_ += dt;
    delay_.push(t_s_, xhat_, v > 0.0 ? 1 : (v < 0.0 ? -1 : 0));
    seen_ += lag_gain_ * (delay_.output() - seen_);
}

ControllerTelemetry SpraydController::telemetry() const {
    return {xhat_ + bias_, x_d_, x_d_ - (xhat_ + bias_)};
}

}  // namespace sprayd::control

#include "control/sprayd_controller.hpp"

#include <algorithm>
#include <cmath>

#include "model/reduced_model.hpp"

namespace sprayd::control {

void read_sprayd_params(config::TableReader& t, SpraydParams& p) {
    t.number("hydraulic_lag_s", p.hydraulic_lag_s, 0.0, 1.0, "s");
    t.number("window_s", p.window_s, 0.001, 0.5, "s");
    t.number("kp_v_per_deg", p.kp_v_per_deg, 1.0, 10000.0, "V/deg");
    t.number("tolerance_pct", p.tolerance_pct, 0.0, 10.0, "% of the set-point");
    t.number("restart_pct", p.restart_pct, 0.0, 20.0, "% of the set-point");
    t.number("bias_rate_rest", p.bias_rate_rest, 0.0, 500.0, "1/s");
    t.number("bias_rate_moving", p.bias_rate_moving, 0.0, 500.0, "1/s");
    t.number("in_flight_deg", p.in_flight_deg, 0.0, 5.0, "deg");
    t.number("section_holdoff_s", p.section_holdoff_s, 0.0, 5.0, "s");
    t.number("speed_learning", p.speed_learning, 0.0, 1.0);
    t.number("learn_min_deg", p.learn_min_deg, 0.0, 10.0, "deg");
    t.number("speed_scale_min", p.speed_scale_min, 0.1, 1.0);
    t.number("speed_scale_max", p.speed_scale_max, 1.0, 10.0);
    t.number("u_max_v", p.u_max_v, 1.0, 48.0, "V");
    if (p.restart_pct < p.tolerance_pct)
        t.problem("restart_pct", "is " + config::format_number(p.restart_pct) +
                                     "; must be at least tolerance_pct (" +
                                     config::format_number(p.tolerance_pct) + ")");
    t.finish();
}

SpraydController::SpraydController(const SpraydParams& p, double dt_s)
    : p_(p),
      dt_s_(dt_s),
      delay_(p.design.delay_closing_s, p.design.delay_opening_s, p.design.delay_slew, dt_s) {
    const auto n = static_cast<std::size_t>(std::max(1.0, std::round(p.window_s / dt_s)));
    ring_meas_.assign(n, 0.0);
    ring_model_.assign(n, 0.0);
    lag_gain_ = p.hydraulic_lag_s > 0.0 ? 1.0 - std::exp(-dt_s / p.hydraulic_lag_s) : 1.0;
    quiet_needed_s_ = p.window_s + 2.0 * p.hydraulic_lag_s;
    reset(2.0e5);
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

double SpraydController::mean_push(std::vector<double>& ring, double& sum, double v) {
    sum += v - ring[ring_pos_];
    ring[ring_pos_] = v;
    return sum / static_cast<double>(ring.size());
}

void SpraydController::start_at(double angle_deg) {
    xhat_ = angle_deg;
    seen_ = xhat_;
    bias_ = 0.0;
    x_d_ = xhat_;
    delay_.reset(t_s_, xhat_);
    std::fill(ring_meas_.begin(), ring_meas_.end(), xhat_);
    std::fill(ring_model_.begin(), ring_model_.end(), xhat_);
    sum_meas_ = sum_model_ = xhat_ * static_cast<double>(ring_meas_.size());
    ring_pos_ = 0;
    holdoff_s_ = 0.0;
    moving_ = false;
    quiet_s_ = 0.0;
    trusted_ = false;
    move_pending_ = false;
}

void SpraydController::reset(double pressure_pa) {
    start_at(model::angle_of_pressure(p_.design, pressure_pa));
    needs_init_ = true;
}

double SpraydController::update(const ControlInput& in) {
    // The period just held: longer than one after missed periods (the plant moved on).
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    const auto& d = p_.design;
    if (in.nozzles_open != last_nozzles_) {
        if (last_nozzles_ >= 0) holdoff_s_ = p_.section_holdoff_s;
        last_nozzles_ = in.nozzles_open;
    }
    if (in.nozzles_total > 0 && in.nozzles_open == 0) {
        // No nozzle open: there is no boom pressure to regulate; hold the valve.
        return 0.0;
    }
    const model::ReducedParams map = map_for(in.nozzles_open, in.nozzles_total);
    if (needs_init_) {
        // The first period after reset(): start the prediction on the measurement, read through
        // the map of the nozzles that are open now.
        start_at(model::angle_of_pressure(map, in.pressure_pa));
        target_acted_ = model::angle_of_pressure(map, in.setpoint_pa);
        needs_init_ = false;
    }
    x_d_ = model::angle_of_pressure(map, in.setpoint_pa);  // (23), live map
    const double x_meas =
        mean_push(ring_meas_, sum_meas_, model::angle_of_pressure(map, in.pressure_pa));
    const double x_seen = mean_push(ring_model_, sum_model_, seen_);
    ring_pos_ = (ring_pos_ + 1) % ring_meas_.size();

    // Learn the bias from what the boom shows against what the prediction says it shows.
    bool settled = false;
    double innovation = 0.0;
    if (holdoff_s_ > 0.0) {
        holdoff_s_ -= dt;
    } else {
        // Fast once the boom shows (nearly) all of the predicted motion, slow while some of it
        // is still in the delay or the lag.
        settled = std::abs(xhat_ - x_seen) < p_.in_flight_deg;
        const double rate = settled ? p_.bias_rate_rest : p_.bias_rate_moving;
        innovation = x_meas - (x_seen + bias_);
        bias_ += std::min(1.0, dt * rate) * innovation;
    }

    // Position the predicted valve with a dead-zone inverse; a quiet band at the target.
    // The bands are set in pressure and turned into angle by the local slope of (20).
    const double e = x_d_ - (xhat_ + bias_);
    const double den = x_d_ + map.gamma_deg;
    const double dsqrtp_dx = den > 0.0 ? (map.alpha * map.gamma_deg - map.beta) / (den * den) : 0.0;
    const double dp_dx = 2.0 * std::sqrt(std::max(in.setpoint_pa, 0.0)) * dsqrtp_dx;  // Pa/deg
    const double pa_per_pct = 0.01 * std::max(in.setpoint_pa, 0.2e5);
    const double tol = dp_dx > 0.0 ? p_.tolerance_pct * pa_per_pct / dp_dx : 0.0;
    const double restart = dp_dx > 0.0 ? p_.restart_pct * pa_per_pct / dp_dx : 0.0;
    // The bias has learnt the boom once the innovation has stayed small for a while.
    quiet_s_ = settled && std::abs(innovation) < tol ? quiet_s_ + dt : 0.0;
    if (quiet_s_ >= quiet_needed_s_) {
        trusted_ = true;
        learn_speed();
    }
    if (!trusted_) {
        // Just started (perhaps on a transient: sections opening as regulation begins): hold
        // the valve until the bias has learnt where the boom says it is.
        target_acted_ = x_d_;
        advance(0.0, dt);
        return 0.0;
    }
    if (!moving_ && std::abs(e) > restart) {
        // A new target (set-point, or the map of other nozzles) is acted on at once. An error
        // that the bias has revealed is acted on only once the bias has finished learning it:
        // half-learnt, it would send the valve on a staircase of small moves.
        const bool new_target = std::abs(x_d_ - target_acted_) > restart;
        if (new_target || quiet_s_ >= quiet_needed_s_) {
            moving_ = true;
            if (!move_pending_) {
                // Remember where this move starts, to learn the valve's speed when it is seen.
                move_pending_ = true;
                move_from_deg_ = xhat_;
                move_bias_deg_ = bias_;
                move_nozzles_ = in.nozzles_open;
            }
            target_acted_ = x_d_;
        }
    }
    if (moving_ && std::abs(x_d_ - target_acted_) > restart) target_acted_ = x_d_;
    if (std::abs(e) < tol) moving_ = false;
    double u = 0.0;
    if (moving_) {
        u = (e > 0.0 ? d.c1_v : -d.c1_v) + p_.kp_v_per_deg * e;
        u = std::clamp(u, -p_.u_max_v, p_.u_max_v);
    }

    advance(u, dt);
    return u;
}

void SpraydController::learn_speed() {
    // The boom now shows the valve at rest: what the move really did is the predicted travel
    // plus what the bias had to learn. Their ratio is the valve's speed against the model (K_m
    // and the dead zone together); later moves are predicted with it. Only moves long enough to
    // tell, with the same nozzles throughout (a new map also moves the bias).
    if (!move_pending_ || moving_) return;
    move_pending_ = false;
    if (p_.speed_learning <= 0.0 || move_nozzles_ != last_nozzles_) return;
    const double predicted = xhat_ - move_from_deg_;
    if (std::abs(predicted) < p_.learn_min_deg) return;
    const double ratio = std::clamp((predicted + bias_ - move_bias_deg_) / predicted, 0.5, 2.0);
    speed_scale_ = std::clamp(speed_scale_ * std::pow(ratio, p_.speed_learning), p_.speed_scale_min,
                              p_.speed_scale_max);
}

void SpraydController::advance(double u, double dt) {
    // The prediction under the voltage applied: (16)-(17) with the learnt speed, the mount's
    // delay, the lag.
    const auto& d = p_.design;
    const double v = speed_scale_ * d.km_deg_per_vs * model::dead_zone(u, d.c0_v, d.c1_v);
    xhat_ += dt * v;
    t_s_ += dt;
    delay_.push(t_s_, xhat_, v > 0.0 ? 1 : (v < 0.0 ? -1 : 0));
    seen_ += lag_gain_ * (delay_.output() - seen_);
}

ControllerTelemetry SpraydController::telemetry() const {
    return {xhat_ + bias_, x_d_, x_d_ - (xhat_ + bias_)};
}

}  // namespace sprayd::control

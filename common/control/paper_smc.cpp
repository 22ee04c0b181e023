#include "control/paper_smc.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "model/reduced_model.hpp"

namespace sprayd::control {

void read_paper_smc_params(config::TableReader& t, PaperSmcParams& p) {
    t.number("E", p.E, 0.0, 1000.0, "1/s");
    t.number("a", p.a, 0.0, 1000.0, "1/s");
    t.number("hhat_s", p.hhat_s, 0.0, 1.0, "s");
    t.number("m1_deg_s", p.m1_deg_s, 0.0, 1000.0, "deg/s");
    t.number("u_max_v", p.u_max_v, 1.0, 48.0, "V");
    std::string sz = p.sign_zero == SignZero::zero   ? "zero"
                     : p.sign_zero == SignZero::plus ? "plus"
                                                     : "minus";
    t.choice("sign_zero", sz, {"zero", "plus", "minus"});
    p.sign_zero = sz == "zero" ? SignZero::zero : sz == "plus" ? SignZero::plus : SignZero::minus;
    t.finish();
}

PaperSmc::PaperSmc(const PaperSmcParams& p, double dt_s, std::string name, bool operator_gains)
    : p_(p), dt_s_(dt_s), name_(std::move(name)), operator_gains_(operator_gains) {
    const double hmax = std::max(p.hhat_max_s, p.hhat_s);
    history_.assign(static_cast<std::size_t>(std::ceil(hmax / dt_s)) + 2, 0.0);
    delay_steps_ = static_cast<std::size_t>(std::lround(p.hhat_s / dt_s));
    reset(2.0e5);
}

bool PaperSmc::set_gains(const Gains& g) {
    if (!operator_gains_) return false;
    p_.E = g.E;
    p_.a = g.a;
    const double cap = static_cast<double>(history_.size() - 2) * dt_s_;
    p_.hhat_s = std::clamp(g.hhat_s, 0.0, cap);
    delay_steps_ = static_cast<std::size_t>(std::lround(p_.hhat_s / dt_s_));
    return true;
}

double PaperSmc::sign(double v) const {
    if (v > 0.0) return 1.0;
    if (v < 0.0) return -1.0;
    switch (p_.sign_zero) {
        case SignZero::plus:
            return 1.0;
        case SignZero::minus:
            return -1.0;
        case SignZero::zero:
            break;
    }
    return 0.0;
}

void PaperSmc::reset(double pressure_pa) {
    // At rest the delayed angle equals the angle: start the observer on the measurement.
    xhat_ = model::angle_of_pressure(p_.design, pressure_pa);
    x_meas_ = xhat_;
    x_d_ = xhat_;
    s_ = 0.0;
    std::fill(history_.begin(), history_.end(), xhat_);
    head_ = 0;
}

double PaperSmc::delayed_estimate() const {
    // x1-hat(t - h-hat), h-hat rounded to whole periods.
    const std::size_t n = history_.size();
    return history_[(head_ + n - delay_steps_ % n) % n];
}

double PaperSmc::update(const ControlInput& in) {
    // The period just held: longer than one after missed periods (the plant moved on).
    const double dt = std::clamp(in.dt_s, dt_s_, 1.0);
    const auto& d = p_.design;
    const double km = d.km_deg_per_vs;
    // x1(t-h) from the measurement: (20) solved for the angle, as (23) does for p_d.
    x_meas_ = model::angle_of_pressure(d, in.pressure_pa);
    x_d_ = model::angle_of_pressure(d, in.setpoint_pa);      // (23)
    s_ = xhat_ - x_d_;                                       // (22)
    const double innovation = x_meas_ - delayed_estimate();  // x1(t-h) - x1-hat(t-h-hat)
    double u = -(p_.u_d() * sign(s_) + p_.E * innovation + p_.a * s_) / km;  // (39)
    u = std::clamp(u, -p_.u_max_v, p_.u_max_v);
    // Observer (21) with the voltage actually applied, held over the period (ZOH of an
    // integrator: exact).
    xhat_ += dt * (km * model::dead_zone(u, d.c0_v, d.c1_v) + p_.E * innovation);
    head_ = (head_ + 1) % history_.size();
    history_[head_] = xhat_;
    return u;
}

ControllerTelemetry PaperSmc::telemetry() const {
    return {xhat_, x_d_, s_};
}

}  // namespace sprayd::control

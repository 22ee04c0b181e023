#include "model/reduced_model.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::model {

double dead_zone(double u, double c0, double c1) {
    if (std::abs(u) < c1) return 0.0;  // (17)
    return u - c0 * (u > 0.0 ? 1.0 : -1.0);
}

double sqrt_pressure_of_angle(const ReducedParams& r, double x_deg) {
    const double den = x_deg + r.gamma_deg;
    if (den <= 0.0) return 0.0;
    const double s = (r.alpha * x_deg + r.beta) / den;  // (20)
    return s > 0.0 ? s : 0.0;
}

double angle_of_pressure(const ReducedParams& r, double pressure_pa) {
    // (23). sqrt(p) is kept below alpha, the pressure of a fully closed return.
    const double sp = std::min(std::sqrt(std::max(0.0, pressure_pa)), r.alpha * (1.0 - 1e-9));
    return (r.beta - r.gamma_deg * sp) / (sp - r.alpha);
}

ReducedModel::ReducedModel(const ReducedParams& r, double sample_dt_s)
    : r_(r), delay_(r.delay_closing_s, r.delay_opening_s, r.delay_slew, sample_dt_s) {
    reset_steady(steady_angle_deg(2.0 * kPaPerBar));
}

void ReducedModel::step(double voltage_v, double dt_s) {
    const double v = r_.km_deg_per_vs * dead_zone(voltage_v, r_.c0_v, r_.c1_v);  // (16)
    x1_ += v * dt_s;  // exact for a held input
    t_ += dt_s;
    delay_.push(t_, x1_, v > 0.0 ? 1 : (v < 0.0 ? -1 : 0));
}

double ReducedModel::measured_pressure_pa() const {
    const double s = sqrt_pressure_of_angle(r_, delay_.output());
    return s * s;
}

void ReducedModel::reset_steady(double valve_deg) {
    x1_ = valve_deg;
    delay_.reset(t_, x1_);
}

double ReducedModel::steady_angle_deg(double pressure_pa) const {
    return angle_of_pressure(r_, pressure_pa);
}

}  // namespace sprayd::model

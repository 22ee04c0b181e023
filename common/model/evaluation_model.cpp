#include "model/evaluation_model.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sprayd::model {

namespace {
constexpr double kDegPerRad = 180.0 / std::numbers::pi;
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// Below this speed the valve counts as at rest for the direction of the delay (0.001 deg/s).
constexpr double kMovingRadS = 1e-3 * kRadPerDeg;
}  // namespace

EvaluationModel::EvaluationModel(const PlantParams& p)
    : p_(p),
      duct_(make_duct(p.duct)),
      delay_(p.valve.delay_closing_s, p.valve.delay_opening_s, p.valve.delay_slew,
             std::min(p.integration.max_substep_s, p.integration.hydraulic_substep_s)),
      rng_(static_cast<uint64_t>(p.sensor.seed)) {
    kp_m3s_ = p.pump.mean_flow_lpm * kM3sPerLpm;
    pump_w_ = 2.0 * std::numbers::pi * p.pump.speed_rpm / 60.0;
    const double kappa = p.accumulator.kappa;
    const double v0 = p.accumulator.gas_volume_l * 1e-3;
    // (8) with the gas at v0 and 0 bar gauge: constant = 10^5 v0^kappa, K_acc =
    // kappa/constant^(1/kappa)
    k_acc_ = kappa / (std::pow(kAtmospherePa, 1.0 / kappa) * v0);
    acc_exp_ = 1.0 / kappa + 1.0;
    crack_pa_ = p.check_valve.crack_bar * kPaPerBar;
    k_cv_ = kp_m3s_ / (p.check_valve.full_flow_overpressure_bar * kPaPerBar);
    g_dc_sqrt_ = std::sqrt(std::max(0.0, duct_.dc_gain()));
    X2_ = DuctVector::Zero(duct_.order());
    set_nozzles_open(p.nozzle.count);
    reset_steady(steady_angle_deg(2.0 * kPaPerBar));
}

void EvaluationModel::set_nozzles_open(int n) {
    nozzles_open_ = std::clamp(n, 0, p_.nozzle.count);
    rn_ = nozzles_open_ > 0 ? nozzle_resistance(p_.nozzle, nozzles_open_) : 0.0;
}

double EvaluationModel::valve_deg() const {
    return theta_ * kDegPerRad;
}
double EvaluationModel::speed_deg_s() const {
    return w_ * kDegPerRad;
}

double EvaluationModel::return_resistance(double x_deg) const {
    return std::max(p_.valve.return_slope * x_deg + p_.valve.return_offset,
                    p_.valve.return_min);  // (19)
}

double EvaluationModel::pump_flow_m3s(double t) const {
    const double s = std::abs(std::sin(pump_w_ * t + p_.pump.phase_rad));
    return kp_m3s_ * (1.0 + p_.pump.ripple * (std::numbers::pi / 2.0 * s - 1.0));  // (12)
}

double EvaluationModel::check_valve_flow_m3s() const {
    return x3_ > crack_pa_ ? k_cv_ * (x3_ - crack_pa_) : 0.0;
}

double EvaluationModel::sensor_pressure_true_pa() const {
    return (duct_.C * X2_)(0) + duct_.D * x3_;  // (7)
}

void EvaluationModel::hydraulic_rhs(double t, double x3, const DuctVector& X2, double xd_deg,
                                    double& dx3, DuctVector& dX2) const {
    const double sx3 = std::sqrt(std::max(0.0, x3));
    const double y = (duct_.C * X2)(0) + duct_.D * x3;                             // (7)
    const double q_return = sx3 / return_resistance(xd_deg);                       // (5)
    const double q_nozzles = rn_ > 0.0 ? std::sqrt(std::max(0.0, y)) / rn_ : 0.0;  // (13)
    const double q_relief = x3 > crack_pa_ ? k_cv_ * (x3 - crack_pa_) : 0.0;
    const double q_acc = pump_flow_m3s(t) - q_return - q_nozzles - q_relief;  // (11)
    dx3 = k_acc_ * std::pow(kAtmospherePa + std::max(x3, -0.99 * kAtmospherePa), acc_exp_) *
          q_acc;                   // (10)
    dX2.noalias() = duct_.A * X2;  // (6)
    dX2 += duct_.B * x3;
}

void EvaluationModel::step_hydraulics(double t, double h, double x_from, double x_to) {
    const double xm = 0.5 * (x_from + x_to);
    double k1, k2, k3, k4;
    DuctVector d1(X2_.size()), d2(X2_.size()), d3(X2_.size()), d4(X2_.size()), tmp(X2_.size());
    hydraulic_rhs(t, x3_, X2_, x_from, k1, d1);
    tmp = X2_ + 0.5 * h * d1;
    hydraulic_rhs(t + 0.5 * h, x3_ + 0.5 * h * k1, tmp, xm, k2, d2);
    tmp = X2_ + 0.5 * h * d2;
    hydraulic_rhs(t + 0.5 * h, x3_ + 0.5 * h * k2, tmp, xm, k3, d3);
    tmp = X2_ + h * d3;
    hydraulic_rhs(t + h, x3_ + h * k3, tmp, x_to, k4, d4);
    x3_ = std::max(0.0, x3_ + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
    X2_ += h / 6.0 * (d1 + 2.0 * d2 + 2.0 * d3 + d4);
}

void EvaluationModel::step_drive(double u, double h) {
    const auto& m = p_.motor;
    const double R = m.resistance_ohm, L = m.inductance_h, Bl = m.torque_constant_nm_per_a;
    const double I = m.inertia_kg_m2, C = m.viscous_nm_s_per_rad;
    if (stuck_) {
        // (3), third case: the ball does not move; (1) with dx1/dt = 0 is linear, solved exactly.
        const double i_inf = u / R;
        i_ = i_inf + (i_ - i_inf) * std::exp(-R * h / L);
        if (std::abs(Bl * i_) >= m.stiction_nm) stuck_ = false;  // breaks away
        return;
    }
    // (3), first and second cases: sliding against F_c in the direction of motion.
    const double sgn = w_ != 0.0 ? (w_ > 0.0 ? 1.0 : -1.0) : (i_ > 0.0 ? 1.0 : -1.0);
    auto f = [&](double i, double w, double& di, double& dw) {
        di = (u - R * i - Bl * w) / L;                   // (1)
        dw = (Bl * i - C * w - m.coulomb_nm * sgn) / I;  // (2)
    };
    double di1, dw1, di2, dw2, di3, dw3, di4, dw4;
    f(i_, w_, di1, dw1);
    f(i_ + 0.5 * h * di1, w_ + 0.5 * h * dw1, di2, dw2);
    f(i_ + 0.5 * h * di2, w_ + 0.5 * h * dw2, di3, dw3);
    f(i_ + h * di3, w_ + h * dw3, di4, dw4);
    const double w_new = w_ + h / 6.0 * (dw1 + 2.0 * dw2 + 2.0 * dw3 + dw4);
    i_ += h / 6.0 * (di1 + 2.0 * di2 + 2.0 * di3 + di4);
    theta_ +=
        h / 6.0 * ((w_) + 2.0 * (w_ + 0.5 * h * dw1) + 2.0 * (w_ + 0.5 * h * dw2) + (w_ + h * dw3));
    w_ = w_new;
    if (w_ * sgn <= 0.0) {
        // The speed reached zero inside the step: the ball sticks, and breaks away again only
        // if |Bl i| >= F_s.
        w_ = 0.0;
        stuck_ = true;
    }
    const double lo = p_.valve.min_deg * kRadPerDeg, hi = p_.valve.max_deg * kRadPerDeg;
    if (theta_ < lo || theta_ > hi) {
        theta_ = std::clamp(theta_, lo, hi);
        w_ = 0.0;
        stuck_ = true;
    }
}

void EvaluationModel::step(double voltage_v, double dt_s) {
    const double u = std::clamp(voltage_v, -p_.motor.supply_v, p_.motor.supply_v);
    // Multirate: the hydraulics (tens of ms) in steps of at most hydraulic_substep_s, each
    // split into valve-drive steps (sub-ms) of at most max_substep_s.
    const auto& ip = p_.integration;
    const int nh = std::max(1, static_cast<int>(std::ceil(dt_s / ip.hydraulic_substep_s - 1e-9)));
    const double hh = dt_s / nh;
    const int nd = std::max(1, static_cast<int>(std::ceil(hh / ip.max_substep_s - 1e-9)));
    const double hd = hh / nd;
    for (int k = 0; k < nh; ++k) {
        const double x_from = delay_.output();
        const double t0 = t_;
        for (int j = 0; j < nd; ++j) {
            step_drive(u, hd);
            t_ += hd;
            const int dir = w_ > kMovingRadS ? 1 : (w_ < -kMovingRadS ? -1 : 0);
            delay_.push(t_, valve_deg(), dir);
        }
        step_hydraulics(t0, hh, x_from, delay_.output());
    }
    measured_pa_ = sensor_pressure_true_pa() + p_.sensor.noise_bar * kPaPerBar * noise_(rng_);
}

double EvaluationModel::mean_flow_balance(double x3, double f_ret) const {
    const double sx3 = std::sqrt(std::max(0.0, x3));
    const double q_noz = rn_ > 0.0 ? g_dc_sqrt_ * sx3 / rn_ : 0.0;
    const double q_cv = x3 > crack_pa_ ? k_cv_ * (x3 - crack_pa_) : 0.0;
    return kp_m3s_ - sx3 / f_ret - q_noz - q_cv;
}

double EvaluationModel::steady_pressure_pa(double valve_deg) const {
    return g_dc_sqrt_ * g_dc_sqrt_ * steady_x3(return_resistance(valve_deg));
}

double EvaluationModel::steady_x3(double f_ret) const {
    // The balance falls with x3: bisection is robust across the relief valve's kink.
    double lo = 0.0, hi = 100.0 * kPaPerBar;
    for (int k = 0; k < 100; ++k) {
        const double mid = 0.5 * (lo + hi);
        (mean_flow_balance(mid, f_ret) > 0.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double EvaluationModel::steady_angle_deg(double pressure_pa) const {
    const double y = std::max(0.0, pressure_pa);
    const double g = g_dc_sqrt_ * g_dc_sqrt_;
    const double x3 = g > 0.0 ? y / g : y;
    const double q_noz = rn_ > 0.0 ? std::sqrt(y) / rn_ : 0.0;
    const double q_cv = x3 > crack_pa_ ? k_cv_ * (x3 - crack_pa_) : 0.0;
    const double q_ret = kp_m3s_ - q_noz - q_cv;
    if (q_ret <= 0.0) return p_.valve.max_deg;  // more than the closed valve can give
    const double f = std::sqrt(x3) / q_ret;
    const double x = (f - p_.valve.return_offset) / p_.valve.return_slope;  // (19) inverted
    return std::clamp(x, p_.valve.min_deg, p_.valve.max_deg);
}

void EvaluationModel::reset_steady(double valve_deg) {
    theta_ = std::clamp(valve_deg, p_.valve.min_deg, p_.valve.max_deg) * kRadPerDeg;
    w_ = 0.0;
    i_ = 0.0;
    stuck_ = true;
    delay_.reset(t_, this->valve_deg());
    x3_ = steady_x3(return_resistance(this->valve_deg()));
    X2_ = duct_.steady_state(x3_);
    measured_pa_ = sensor_pressure_true_pa();
}

}  // namespace sprayd::model

// The evaluation model of section III: eqs (1)-(14) with output (7).
//
//   motor electrics (1), rotor mechanics (2) with stick/slip friction (3),
//   return flow (5) through the delayed valve angle (DirectionDelay), duct (6)-(7),
//   accumulator (10) with the polytropic law (8), pump ripple (12), nozzles (13),
//   and the relief (check) valve that limits the circuit to 7 bar.
//
// The valve drive is stepped with RK4 between friction events; a stuck valve integrates only
// the (linear) electrics, exactly. The hydraulics are stepped with RK4. All state is inline or
// allocated in the constructor: step() is real-time safe.
#pragma once

#include <random>

#include "model/direction_delay.hpp"
#include "model/duct.hpp"
#include "model/plant.hpp"
#include "model/plant_params.hpp"

namespace sprayd::model {

class EvaluationModel final : public Plant {
  public:
    explicit EvaluationModel(const PlantParams& p);

    void step(double voltage_v, double dt_s) override;
    double measured_pressure_pa() const override { return measured_pa_; }
    double valve_deg() const override;
    void set_nozzles_open(int n) override;
    int nozzles_open() const override { return nozzles_open_; }
    int nozzles_total() const override { return p_.nozzle.count; }
    double time_s() const override { return t_; }
    void reset_steady(double valve_deg) override;
    double steady_angle_deg(double pressure_pa) const override;

    /// Steady-state sensor pressure (mean pump flow) for a valve angle, Pa.
    double steady_pressure_pa(double valve_deg) const;

    // Observables for tests and plots.
    double sensor_pressure_true_pa() const;           // y (7), without noise
    double valve_pressure_pa() const { return x3_; }  // x3, directly after the valve
    double delayed_valve_deg() const { return delay_.output(); }
    double delay_s() const { return delay_.delay_s(); }
    double current_a() const { return i_; }
    double speed_deg_s() const;
    bool stuck() const { return stuck_; }
    double pump_flow_m3s(double t) const;
    double check_valve_flow_m3s() const;
    const PlantParams& params() const { return p_; }
    const StateSpace& duct() const { return duct_; }

  private:
    void step_drive(double u, double h);
    void step_hydraulics(double t, double h, double x_from_deg, double x_to_deg);
    // d/dt of [x3, X2] at time t with the return seeing angle xd (degrees).
    void hydraulic_rhs(double t, double x3, const DuctVector& X2, double xd_deg, double& dx3,
                       DuctVector& dX2) const;
    double return_resistance(double x_deg) const;
    double mean_flow_balance(double x3, double f_ret) const;
    double steady_x3(double f_ret) const;

    PlantParams p_;
    StateSpace duct_;
    DirectionDelay delay_;

    // Derived constants.
    double kp_m3s_ = 0;   // K_p
    double pump_w_ = 0;   // omega (12), rad/s
    double k_acc_ = 0;    // K_acc (10)
    double acc_exp_ = 0;  // 1/kappa + 1
    double k_cv_ = 0;     // relief conductance, m^3/(s Pa)
    double crack_pa_ = 0;
    double rn_ = 0;         // R_n (13) for the open nozzles
    double g_dc_sqrt_ = 1;  // sqrt(D - C A^-1 B)

    // State.
    double t_ = 0;
    double i_ = 0;      // A
    double w_ = 0;      // rad/s
    double theta_ = 0;  // rad
    bool stuck_ = true;
    double x3_ = 0;  // Pa
    DuctVector X2_;
    int nozzles_open_ = 0;
    double measured_pa_ = 0;

    std::mt19937_64 rng_;
    std::normal_distribution<double> noise_{0.0, 1.0};
};

}  // namespace sprayd::model

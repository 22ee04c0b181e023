// The reduced model (16)-(20): an integrator behind a dead zone, seen through the delayed angle.
#pragma once

#include "model/direction_delay.hpp"
#include "model/plant.hpp"
#include "model/plant_params.hpp"

namespace sprayd::model {

/// f_d(u) of (17): u - c0 sign(u) where |u| >= c1, 0 inside the dead zone.
double dead_zone(double u, double c0, double c1);

/// sqrt(y) of (20) for a (delayed) valve angle; 0 where (20) would go negative.
double sqrt_pressure_of_angle(const ReducedParams& r, double x_deg);
/// (23): the angle that gives the pressure `pressure_pa` in steady state.
double angle_of_pressure(const ReducedParams& r, double pressure_pa);

class ReducedModel final : public Plant {
  public:
    /// `sample_dt_s`: the smallest step that will be used (sizes the delay buffer).
    explicit ReducedModel(const ReducedParams& r, double sample_dt_s = 0.001);

    void step(double voltage_v, double dt_s) override;
    double measured_pressure_pa() const override;
    double valve_deg() const override { return x1_; }
    /// The reduced model has no nozzle input: Table II holds for the nozzles it was reduced at.
    void set_nozzles_open(int n) override { nozzles_ = n; }
    int nozzles_open() const override { return nozzles_; }
    int nozzles_total() const override { return 0; }
    double time_s() const override { return t_; }
    void reset_steady(double valve_deg) override;
    double steady_angle_deg(double pressure_pa) const override;

    double delayed_valve_deg() const { return delay_.output(); }
    const ReducedParams& params() const { return r_; }

  private:
    ReducedParams r_;
    DirectionDelay delay_;
    double t_ = 0;
    double x1_ = 0;
    int nozzles_ = 0;
};

}  // namespace sprayd::model

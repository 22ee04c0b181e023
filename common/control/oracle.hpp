// The physical limit, as a yardstick: a controller that knows the plant. It reads the true valve
// angle and the angle whose steady state gives the set-point with the nozzles open now, and
// drives full voltage until the valve is exactly there. Nothing faster is possible with this
// motor and this mount; the delay and the hydraulics still stand between the valve and the
// pressure. A move never ends with a reversal: in the model a reversal switches the mount onto
// its shorter delay and shows the last move early, an artefact no real valve can be relied on
// for (the paper could not explain its delays). Only a benchmark can build it (it holds the
// simulated plant itself).
#pragma once

#include <array>

#include "control/controller.hpp"
#include "model/evaluation_model.hpp"

namespace sprayd::control {

class Oracle final : public Controller {
  public:
    /// `plant` must outlive the controller; it is read, never stepped.
    Oracle(const model::EvaluationModel& plant, double u_max_v = 14.0, double dt_s = 0.001);

    std::string_view name() const override { return "oracle"; }
    void reset(double pressure_pa) override;
    double update(const ControlInput& in) override;
    ControllerTelemetry telemetry() const override;

  private:
    const model::EvaluationModel& plant_;
    double u_max_v_;
    double dt_s_;
    double km_deg_per_vs_ = 0.0;  // the plant's own, from its physical parameters
    double c0_v_ = 0.0;
    double c1_v_ = 0.0;
    double coast_s_ = 0.0;             // distance the valve coasts after a cut, per deg/s of speed
    std::array<double, 48> push_v_{};  // one-period pushes from rest ...
    std::array<double, 48> push_deg_{};  // ... and how far each takes the valve
    double target_deg_ = 0.0;
    double valve_deg_ = 0.0;
};

}  // namespace sprayd::control

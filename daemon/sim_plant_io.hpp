// The simulated sprayer: the evaluation model in-process, stepped by the loop, driven by a
// scenario (speed, section switches, faults).
#pragma once

#include "model/evaluation_model.hpp"
#include "plant_io.hpp"
#include "sim/scenario.hpp"

namespace sprayd::daemon {

class SimPlantIo final : public PlantIo {
  public:
    /// At rest with the sections closed (sprayd starts in off), the valve where the boom reads
    /// `initial_bar` with every section open, but no further closed than where the closed
    /// boom reads `closed_max_bar`: a valve at a high set-point's angle dead-heads a closed
    /// boom past the overpressure limit.
    SimPlantIo(const sim::Scenario& scenario, int sections, int nozzles_per_section,
               double initial_bar, double closed_max_bar = 6.0);

    std::string_view name() const override { return "sim"; }
    PlantStatus read(double t_s, PlantReading& r) override;
    PlantStatus write(double t_s, double dt_s, double voltage_v, std::uint32_t sections) override;
    int nozzles_for(std::uint32_t sections) const override;
    int nozzles_total() const override { return sections_ * per_section_; }
    double true_valve_deg() const override { return model_.valve_deg(); }
    bool gives_speed() const override { return !scenario_.speed.empty(); }

    const model::EvaluationModel& model() const { return model_; }

  private:
    sim::Scenario scenario_;
    model::EvaluationModel model_;
    int sections_;
    int per_section_;
    std::size_t next_switch_ = 0;
    double stuck_pa_ = 0.0;
    double last_pa_ = 0.0;
    bool was_stuck_ = false;
    double stall_done_until_ = -1.0;
};

}  // namespace sprayd::daemon

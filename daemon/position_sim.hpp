// The simulated sprayer's position: it drives the scenario's [track] at the loop's speed, and
// has no fix while a gps_lost fault is active.
#pragma once

#include "position_source.hpp"
#include "record/field_track.hpp"
#include "record/geo.hpp"
#include "sim/scenario.hpp"

namespace sprayd::daemon {

class SimPositionSource final : public PositionSource {
  public:
    explicit SimPositionSource(sim::Scenario scenario);
    PositionFix at(const RtSample& s) override;
    std::string describe() const override;

  private:
    sim::Scenario scenario_;
    record::FieldTrack track_;
    record::LocalProjection proj_;
    double distance_m_ = 0.0, last_t_s_ = -1.0;
};

}  // namespace sprayd::daemon

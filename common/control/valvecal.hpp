// The valve logic of commercial rate consoles, set by a four-digit "valve calibration number"
// (Raven's valve cal): backlash, valve speed, brake point, dead band. It sees only the error
// against the target, corrects in pulses of full voltage, and rests in between:
//
//   - every correction cycle it reads the error e (% of the set-point) through a moving mean
//     over one pump-ripple period;
//   - dead band digit 1-9: no correction while |e| < that many %;
//   - valve speed digit 1-9 (slow to fast): the pulse is speed x pulse_ms_per_pct ms long per %
//     of error, at most the whole cycle;
//   - brake point digit 0-9 (0 = 5 %, n = 10 n %): within it the pulses are brake_factor as long,
//     so the valve turns slower as it nears the target and does not overshoot;
//   - backlash digit 1-9: the first pulse after a change of direction is that many
//     x backlash_ms ms longer, to take up the play.
//
// The defaults are tuned on this circuit (docs/CONTROL.md says how): a console installer's best.
#pragma once

#include "config/toml_reader.hpp"
#include "control/controller.hpp"
#include "control/moving_mean.hpp"
#include "model/plant_params.hpp"

namespace sprayd::control {

struct ValveCalParams {
    model::ReducedParams design;    // only for the telemetry's angle (the map (20))
    int backlash = 1;               // digit 1: 1-9
    int speed = 3;                  // digit 2: 1-9
    int brake_point = 6;            // digit 3: 0-9
    int dead_band = 1;              // digit 4: 1-9 (%)
    double cycle_s = 0.3;           // the console's correction cycle
    double pulse_ms_per_pct = 0.5;  // pulse length per % error and per speed step
    double brake_factor = 0.5;      // pulse length within the brake point, relative
    double backlash_ms = 10.0;      // per backlash step
    double window_s = 1.0 / 23.0;   // moving mean over one pump-ripple period
    double u_max_v = 14.0;          // the pulse voltage

    /// The calibration number as a console shows it, e.g. 1521.
    int number() const { return backlash * 1000 + speed * 100 + brake_point * 10 + dead_band; }
    double brake_point_pct() const { return brake_point == 0 ? 5.0 : 10.0 * brake_point; }
};

/// Reads `[controller.valvecal]`: backlash, speed, brake_point, dead_band (the four digits),
/// cycle_s, pulse_ms_per_pct, brake_factor, backlash_ms, window_s, u_max_v.
void read_valvecal_params(config::TableReader& t, ValveCalParams& p);

class ValveCal final : public Controller {
  public:
    explicit ValveCal(const ValveCalParams& p, double dt_s = 0.001);

    std::string_view name() const override { return "valvecal"; }
    /// At rest, the next cycle starts now.
    void reset(double pressure_pa) override;
    double update(const ControlInput& in) override;
    ControllerTelemetry telemetry() const override;

  private:
    ValveCalParams p_;
    double dt_s_;
    MovingMean mean_;
    double cycle_left_s_ = 0.0;  // until the next correction
    double pulse_left_s_ = 0.0;  // of the pulse being given
    int direction_ = 0;          // of the pulse being given
    int last_direction_ = 0;     // of the last pulse given
    double error_pct_ = 0.0;
    double y_pa_ = 0.0;
    double setpoint_pa_ = 0.0;
};

}  // namespace sprayd::control

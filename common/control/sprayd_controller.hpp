// sprayd's own pressure controller: a delay-aware predictor with a dead-zone inverse.
//
// The paper's observer (21) compares the measured, delayed angle with the estimate at
// t - h-hat; its sign() term then switches the motor across the dead zone every period, and
// a motor that filters that switching sees a mean voltage inside the dead zone and stops short.
// This controller instead:
//   - predicts the valve angle x-hat with the reduced model (16)-(17) of the voltage it applied,
//     and what the boom will *see* of it: the direction-dependent delay of the mount and the
//     hydraulic lag, exactly as the plant delays it;
//   - reads the angle from the pressure through the map (20) for the nozzles open *now*, so a
//     section switch moves the target angle in the same period (feed-forward);
//   - corrects the prediction by a bias b, learnt from the difference between the measured
//     and the predicted *seen* angle: that comparison has no delay in it, so b cannot destabilise
//     the loop; it is learnt fast once the valve has been at rest long enough for the boom to
//     show where it is, and slowly while it moves;
//   - drives x-hat + b to the target with the dead-zone inverse c1 sign(e) + k_p e, and stops
//     inside a small band (with hysteresis) so that at the set-point the motor is quiet.
// At rest x-hat + b equals the measured angle, so stopping at the target angle means y = p_d
// whatever the error of the map: no steady-state error. docs/CONTROL.md has the argument.
#pragma once

#include <vector>

#include "config/toml_reader.hpp"
#include "control/controller.hpp"
#include "model/direction_delay.hpp"
#include "model/plant_params.hpp"

namespace sprayd::control {

struct SpraydParams {
    model::ReducedParams design;     // K_m, dead zone, map (20), the two delays
    double hydraulic_lag_s = 0.08;   // first-order lag from return to boom
    double window_s = 1.0 / 23.0;    // moving mean over one ripple period of the pump
    double kp_v_per_deg = 60.0;      // position gain beyond the dead-zone inverse
    double tolerance_pct = 0.25;     // stop inside this band around the set-point ...
    double restart_pct = 0.6;        // ... and start again beyond this one
    double bias_rate_rest = 40.0;    // 1/s, once the boom shows the resting valve
    double bias_rate_moving = 0.5;   // 1/s, while the boom still shows a move
    double in_flight_deg = 0.01;     // "at rest": less than this still in the delay and lag
    double section_holdoff_s = 0.3;  // bias frozen this long after a section switch
    double speed_learning = 1.0;     // share of a move's measured speed error learnt (0: off)
    double learn_min_deg = 0.1;      // moves shorter than this teach nothing
    double speed_scale_min = 0.4;    // the learnt speed stays within these factors of the
    double speed_scale_max = 2.5;    // model's K_m (16)
    double u_max_v = 14.0;
};

void read_sprayd_params(config::TableReader& t, SpraydParams& p);

class SpraydController final : public Controller {
  public:
    explicit SpraydController(const SpraydParams& p, double dt_s = 0.001);

    std::string_view name() const override { return "sprayd"; }
    void reset(double pressure_pa) override;
    double update(const ControlInput& in) override;
    ControllerTelemetry telemetry() const override;

    double bias_deg() const { return bias_; }
    /// The valve's speed learnt from completed moves, as a factor on the model's.
    double speed_scale() const { return speed_scale_; }

  private:
    model::ReducedParams map_for(int nozzles_open, int nozzles_total) const;
    double mean_push(std::vector<double>& ring, double& sum, double v);
    void start_at(double angle_deg);
    void advance(double u, double dt);
    void learn_speed();

    SpraydParams p_;
    double dt_s_;
    model::DirectionDelay delay_;
    std::vector<double> ring_meas_, ring_model_;  // window_s of samples, sized once
    double sum_meas_ = 0, sum_model_ = 0;
    std::size_t ring_pos_ = 0;
    double xhat_ = 0;  // predicted valve angle
    double seen_ = 0;  // predicted angle as the boom shows it (delayed, lagged)
    double bias_ = 0;
    double x_d_ = 0;
    double holdoff_s_ = 0;
    bool moving_ = false;
    int last_nozzles_ = -1;
    bool needs_init_ = true;
    double target_acted_ = 0;  // the target angle the last move was started for
    double quiet_s_ = 0;       // how long the bias has agreed with the boom
    double quiet_needed_s_ = 0;
    bool trusted_ = false;  // the bias has agreed with the boom once since the start
    double lag_gain_ = 1.0;
    double speed_scale_ = 1.0;   // learnt; kept across reset(): it is the valve's, not the run's
    bool move_pending_ = false;  // a move whose outcome the boom has not shown yet
    double move_from_deg_ = 0.0;
    double move_bias_deg_ = 0.0;
    int move_nozzles_ = -1;
    double t_s_ = 0;
};

}  // namespace sprayd::control

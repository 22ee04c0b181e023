// sprayd's own pressure controller: a delay-aware predictor of a valve it learns as it goes.
//
// The paper's observer (21) compares the measured, delayed angle with the estimate at
// t - h-hat; its sign() term then switches the motor across the dead zone every period, and
// a motor that filters that switching sees a mean voltage inside the dead zone and stops short.
// This controller instead:
//   - predicts the valve angle x-hat with the reduced model (16)-(17) of the voltage it applied,
//     and what the boom will *see* of it: the direction-dependent delay of the mount and the
//     hydraulic lag, exactly as the plant delays it;
//   - reads the angle from the pressure through the map (20) for the nozzles open *now*, so a
//     section switch moves the target angle in the same period (feed-forward), averaged over
//     one ripple period of the pump, a period it measures from the signal;
//   - corrects the prediction by a bias b, learnt from the difference between the measured
//     and the predicted *seen* angle: that comparison has no delay in it, so b cannot destabilise
//     the loop; it is learnt fast once the valve has been at rest long enough for the boom to
//     show where it is, and slowly while it moves;
//   - learns the valve per direction: its speed and the voltage at which it stops (a least-squares
//     fit over finished moves) and the voltage at which it starts (raised when a drive shows
//     nothing at the boom: a stall), every one of them bounded; kept across reset();
//   - watches a weak drive near the target (a creep): where the boom shows the valve moving much
//     slower than predicted, the stop voltage of that direction goes up to what the boom showed
//     (bounded by the drive itself) and the bias takes what the boom shows at once;
//   - shortens a correction at a set-point where the last one went further than predicted
//     (the map (20) of the nozzles fitted steeper there than the design's; bounded);
//   - drives x-hat + b to the target with the dead-zone inverse c1 sign(e) + k_p e, and stops
//     inside a small band (with hysteresis) so that at the set-point the motor is quiet; the
//     band widens (bounded) when corrections hunt;
//   - aims its first move towards higher pressure short of the target where a valve faster than
//     the model could carry it past the overpressure limit.
// At rest x-hat + b equals the measured angle, so stopping at the target angle means y = p_d
// whatever the error of the map: no steady-state error. docs/CONTROL.md has the argument.
#pragma once

#include <array>
#include <vector>

#include "config/toml_reader.hpp"
#include "control/controller.hpp"
#include "control/ripple_period.hpp"
#include "model/direction_delay.hpp"
#include "model/plant_params.hpp"

namespace sprayd::control {

struct SpraydParams {
    model::ReducedParams design;        // K_m, dead zone, map (20), the two delays
    double hydraulic_lag_s = 0.08;      // first-order lag from return to boom
    double window_s = 1.0 / 23.0;       // the ripple period assumed until one is measured
    double ripple_min_s = 0.025;        // the ripple period is searched in this range: a two-piston
    double ripple_max_s = 0.08;         // pump at 375-1200 rpm
    double motor_lag_s = 0.0014;        // the motor's electrical plus mechanical time constants
    double kp_v_per_deg = 60.0;         // position gain beyond the dead-zone inverse
    double tolerance_pct = 0.25;        // stop inside this band around the set-point ...
    double restart_pct = 0.6;           // ... and start again beyond this one
    double band_scale_max = 3.0;        // the bands widen up to this factor on a valve that hunts
    double bias_rate_rest = 40.0;       // 1/s, once the boom shows the resting valve
    double bias_rate_moving = 0.5;      // 1/s, while the boom still shows a move
    double bias_rate_ramp = 0.5;        // 1/s, likewise while following a moving set-point
    double in_flight_deg = 0.01;        // "at rest": less than this still in the delay and lag
    double section_holdoff_s = 0.3;     // bias frozen this long after a section switch
    double speed_learning = 1.0;        // share of a move's travel error learnt (0: off)
    double learn_min_deg = 0.005;       // moves shorter than this teach nothing
    double speed_scale_min = 0.3;       // the learnt speed stays within these factors of the
    double speed_scale_max = 3.0;       // model's K_m (16)
    double deadzone_scale_min = 0.3;    // the learnt stop and start voltages stay within these
    double deadzone_scale_max = 4.5;    // factors of the model's c1 (17) (and under u_max - 1 V)
    double stall_margin_s = 0.2;        // a drive unseen this long after the boom should show it
    double creep_ratio = 2.0 / 3.0;     // a weak drive the boom shows under this share of the
                                        // predicted speed is a creep (0: off) ...
    double creep_drive_v = 1.5;         // ... a drive this far above the start voltage at most,
    double creep_window_s = 0.25;       // ... judged over windows this long
    double landing_gain_max = 3.0;      // a correction that went further than predicted shortens
                                        // the next one at that set-point by up to this (1: off)
    double idle_guard_s = 1.0;          // an error beyond the band is acted on after this at most
    double first_move_ratio = 3.0;      // a first move up is aimed as if the valve were this fast
    double first_move_limit_bar = 6.0;  // ... so as to stay under this pressure
    double first_move_km_max_deg_per_vs = 5.13;  // ... but no faster than the fastest valve it
                                                  // guards against (0: first_move_ratio alone)
    double beyond_seen_ratio = 1.2;     // a move up past the highest pressure seen, likewise
    double ripple_margin = 1.0;         // share of the boom's measured rise above its ripple mean
                                        // kept under first_move_limit_bar as well (0: the mean)
    double ripple_forget_s = 10.0;      // that rise is forgotten over this time
    double u_max_v = 14.0;
    double setpoint_lead = 1.0;    // share of the mount's delay plus the lag that the target leads
                                   // a moving set-point by (0: off)
    double ramp_max_bar_s = 5.0;   // a set-point moving faster than this is a step, not a ramp
    double ramp_filter_s = 0.05;   // the set-point's slope through this first-order lag
    double delay_learning = 0.5;   // share of a move's onset error learnt into the mount's delay
                                   // of that direction (0: the design's delays)
    double delay_min_s = 0.04;     // the learnt delays stay within these (the longest at most
    double delay_max_s = 0.45;     // twice the design's longer delay)
    double lag_learning = 0.5;     // share of a move's error of the hydraulic lag learnt (0: the
                                   // design's hydraulic_lag_s)
    double in_flight_share = 0.1;  // "at rest" also once less than this share of the move is still
                                   // in the delay and lag
    double lag_min_s = 0.08;       // the learnt hydraulic lag stays within these (the design's
                                   // lag is the shortest: a short one is what noise teaches)
    double lag_max_s = 0.6;
    double valve_min_deg = 0.0;   // the ball's end stops: a valve driven from outside (a jog,
    double valve_max_deg = 90.0;  // the opening on overpressure) stops there
};

void read_sprayd_params(config::TableReader& t, SpraydParams& p);

/// What the controller has learnt of one direction of the valve (0: closing, pressure up;
/// 1: opening).
struct ValveSide {
    double speed_scale = 1.0;     // K_m of this direction as a factor on the model's
    double stop_v = 0.0;          // below this a moving valve stops (c0 of (17))
    double start_v = 0.0;         // above this a resting valve starts (c1 of (17))
    int moves = 0;                // finished moves it has learnt from
    int stalls = 0;               // drives that the boom showed nothing of
    int creeps = 0;               // weak drives that the boom showed much slower than predicted
    double landing_gain = 1.0;    // how much further than predicted the last correction went
    double landing_at_pa = -1.0;  // ... at this set-point (-1: none) ...
    int landing_nozzles = -1;     // ... with this many nozzles open
    std::array<double, 3> cov{};  // covariance of (speed_scale, speed_scale stop_v): xx, xy, yy
};

class SpraydController final : public Controller {
  public:
    explicit SpraydController(const SpraydParams& p, double dt_s = 0.001);

    std::string_view name() const override { return "sprayd"; }
    /// A new run on the same valve: what was learnt of the valve (both sides, the bias, the
    /// ripple period, the bands) is kept.
    void reset(double pressure_pa) override;
    double update(const ControlInput& in) override;
    ControllerTelemetry telemetry() const override;
    /// The prediction follows the voltage the valve was given, and the bias keeps learning from
    /// the boom while it reads: the estimate is of the valve as it was really driven, and the
    /// first update() after reset() goes on from it (a prediction that missed no period).
    void follow(double voltage_v, const ControlInput& in) override;

    double bias_deg() const { return bias_; }
    const ValveSide& side(int i) const { return side_[static_cast<std::size_t>(i)]; }
    /// The ripple period in use, s.
    double window_s() const { return static_cast<double>(window_) * dt_s_; }
    double band_scale() const { return band_scale_; }
    /// How far the boom has risen above its ripple mean at rest, as a share of the mean.
    double ripple_share() const { return ripple_rel_; }
    /// The hydraulic lag in use, s.
    double lag_s() const { return lag_s_; }
    /// The mount's delay in use for moves closing (0) and opening (1), s.
    double delay_s(int side) const { return delay_s_[static_cast<std::size_t>(side)]; }

  private:
    struct Observation {
        double x_meas = 0.0;  // the measured angle over one ripple period
        double x_seen = 0.0;  // the predicted seen angle, likewise
        double innovation = 0.0;
        bool settled = false;  // nothing of the prediction still in the delay or the lag
    };
    model::ReducedParams map_for(int nozzles_open, int nozzles_total) const;
    bool continuous(const ControlInput& in);  // this period follows the last one seen
    void track_nozzles(int nozzles_open);
    Observation observe(const ControlInput& in, const model::ReducedParams& map, double dt);
    void restart_run();                  // the run's state, the prediction kept
    void refill_meas(double angle_deg);  // the measurement's ring, from a boom that was closed
    void push_rings(double meas, double model);
    double mean_meas() const;  // the measured angle over one ripple period
    double mean_seen() const;  // the predicted seen angle, likewise
    void start_at(double angle_deg);
    void reseat();
    void begin_move(int nozzles_open);
    void advance(double u, double dt, bool at_stops = false);
    double led_setpoint_pa(double setpoint_pa, double dt);
    void track_ripple(double pressure_pa, const model::ReducedParams& map, const Observation& ob,
                      double dt);
    void learn_move();
    void arm_onset(int side, double travel_deg);
    void set_lag(double lag_s);
    void learn_lag(double travel_meas_deg, double travel_pred_deg);
    void watch_onset(double x_meas, double x_seen);
    void check_stall(double x_meas, double x_seen, double thresh_deg);
    void raise_start(int side);  // a stall: the start voltage goes up (bounded)
    void watch_creep(double u, double x_meas, double x_seen, double band_deg, double dt);
    void restart_creep(int side);
    void learn_landing(ValveSide& sd, double predicted_deg, double travel_deg, double dir);
    double landing_aim(int side, double x_now, const ControlInput& in, double restart) const;
    static int side_of(double u) { return u > 0.0 ? 0 : 1; }

    SpraydParams p_;
    double dt_s_;
    model::DirectionDelay delay_;
    RipplePeriod ripple_;
    std::size_t window_;                          // samples of the means, the ripple period
    std::vector<double> ring_meas_, ring_model_;  // the last ripple_max_s of samples, sized once
    double sum_meas_ = 0, sum_model_ = 0;
    std::size_t ring_pos_ = 0;
    double xhat_ = 0;  // predicted valve angle
    double seen_ = 0;  // predicted angle as the boom shows it (delayed, lagged)
    double bias_ = 0;
    double x_d_ = 0;
    double aim_ = 0;  // the angle the current move drives to (x_d_, or short of it)
    double holdoff_s_ = 0;
    bool moving_ = false;
    int last_nozzles_ = -1;
    bool needs_init_ = true;
    double target_acted_ = 0;  // the target angle the last move was started for
    double quiet_s_ = 0;       // how long the bias has agreed with the boom
    double idle_s_ = 0;        // how long since the last move ended
    double quiet_needed_s_ = 0;
    bool trusted_ = false;      // the bias has agreed with the boom once since the start
    double untrusted_s_ = 0.0;  // how long the bias has learnt at rest without being trusted
    double lag_gain_ = 1.0;
    double lag_s_ = 0.0;  // the hydraulic lag in use (learnt)
    double motor_gain_ = 1.0;
    double vel_ = 0.0;  // predicted valve speed, deg/s
    std::array<ValveSide, 2> side_{};
    double band_scale_ = 1.0;
    double caution_base_ = 1.0;      // the first move's ratio on the design's K_m (first_caution())
    double caution_ratio_ = 1.0;     // caution_base_, raised by moves cut short from outside
    int last_correction_side_ = -1;  // the side of the last correction (not a new target)
    int alternations_ = 0;           // corrections in a row that reversed the one before
    // The move whose outcome the boom has not shown yet.
    bool move_pending_ = false;
    double move_from_deg_ = 0.0;
    double move_bias_deg_ = 0.0;
    int move_nozzles_ = -1;
    std::array<double, 2> move_volt_s_{};  // integral of |u| while driven, per side (V s)
    std::array<double, 2> move_time_s_{};  // time driven, per side
    double move_meas_from_ = 0.0;          // the boom's angle where the move began
    double move_seen_from_ = 0.0;          // the predicted seen angle, likewise
    double move_area_meas_ = 0.0;          // integral of (measured - where it began), deg s
    double move_area_seen_ = 0.0;          // integral of (predicted seen - where it began), deg s
    bool move_followed_ = false;           // the target moved during the move (a ramp)
    bool move_correction_ = false;         // the move corrects a landing (no new target)
    double move_setpoint_pa_ = 0.0;        // the set-point it was made for
    double move_peak_pa_ = 0.0;            // the highest boom pressure during the move
    double seen_max_pa_ = 0.0;             // the highest boom pressure seen since start-up
    double ripple_rel_ = 0.0;              // the boom's largest rise above its mean at rest, share
    double x_floor_ = 0.0;                 // the angle of kStallFloorPa on the live map
    // The stall watch of the current drive.
    double stall_meas_from_ = 0.0;
    double stall_seen_from_ = 0.0;
    double stall_seen_at_s_ = -1.0;  // when the prediction said the boom shows the drive
    double stall_bias_from_ = 0.0;
    int stall_side_ = -1;
    double t_s_ = 0;
    // The creep watch of the current weak drive (creep_window_s windows).
    struct Creep {
        int side = -1;           // the side of the weak drive, -1: none
        double t_begin_s = 0.0;  // when it began
        double meas_from = 0.0;  // the window's start: the boom's angle ...
        double seen_from = 0.0;  // ... and the predicted seen angle
        double volt_s = 0.0;     // integral of |u| over the window, V s
        double time_s = 0.0;     // the window's length so far, s
    } creep_;
    // The mount's delay per direction (0 closing, 1 opening), learnt from when the boom starts
    // to show a move from rest against when the prediction does.
    std::array<double, 2> delay_s_{};
    struct Onset {
        bool armed = false;
        int side = -1;
        int nozzles = -1;
        double thresh_deg = 0.0;  // this much of the move marks its onset
        double seen_from = 0.0, meas_from = 0.0;
        double t_begin_s = 0.0, t_seen_s = -1.0, t_meas_s = -1.0;
    } onset_;
    // The set-point's slope, for the lead of a moving target.
    double last_sp_pa_ = -1.0;
    double sp_rate_pa_s_ = 0.0;
    // Following the valve while another drives it.
    double last_in_t_s_ = -1.0;  // the loop's time of the last period seen
    bool tracked_ = false;       // the prediction has seen every period since it was seated
    bool rings_stale_ = false;   // the boom was closed: the measurement's ring is not its own
};

}  // namespace sprayd::control

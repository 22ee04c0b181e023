// The commissioning sequence (docs/CALIBRATE.md) as a controller of the 1 kHz loop: it drives
// the valve through probes, pulses and holds while the supervisor stays above it (overpressure,
// a lost or implausible signal), and records every period for the fits (identify.hpp).
//
// Phases: ripple (hold), breakaway closing and opening (bisection of the voltage that starts the
// valve: c1), speed (pulses at two voltages each way: K_m, c0, the delays, the lag), map (steady
// points of (20)), the fine breakaway (a second bisection near c0, each probe long enough that
// a valve that broke away would show), and, with the angle reference on, the open end stop and
// the way back.
//
// Everything is allocated in the constructor; update() is real-time safe. One thread (the
// loop's) runs it; another may read state(), phase(), percent() at any time and record() once
// state() is done or aborted.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include "calibrate/params.hpp"
#include "control/controller.hpp"
#include "control/ripple_period.hpp"

namespace sprayd::calibrate {

enum class Phase : std::uint8_t {
    idle,
    ripple,
    breakaway_close,
    breakaway_open,
    speed,
    map,
    breakaway_fine_close,
    breakaway_fine_open,
    open_stop,
    approach,
    back,
    done
};
std::string_view phase_name(Phase p);
/// What the phase measures, in a sentence for the technician.
std::string_view phase_measuring(Phase p);

enum class RunState : std::uint8_t { idle, running, done, aborted };
std::string_view run_state_name(RunState s);

enum class AbortReason : std::uint8_t {
    none,
    operator_request,  // sprayctl Ctrl-C, spraytop Esc, "abort"
    write_request,     // another write request arrived
    mode_change,       // the mode left the sequence's hands
    pressure_signal,   // lost, out of range, stuck, or the supervisor took over
    over_limit,        // the pressure went above [calibrate] max_bar
    under_limit,       // ... below min_bar outside the angle reference
    time_limit,        // [calibrate] max_s passed
    no_movement,       // the valve never moved, up to voltage_max_v
};
std::string_view abort_text(AbortReason r);

enum class MoveKind : std::uint8_t { probe, pulse, stop, approach };

/// One drive of the valve: the voltage from sample `start` up to (not including) `end`.
struct Move {
    std::size_t start = 0;
    std::size_t end = 0;
    double voltage_v = 0.0;
    MoveKind kind = MoveKind::pulse;
    Phase phase = Phase::idle;
    bool moved = false;  // the pressure changed by more than the noise after it
};

/// Everything the fits need. Sample i is the pressure read in period i; voltage i is what the
/// sequence asked for after reading it.
struct Record {
    double dt_s = 0.001;
    // Allocated once, not touched until written: an idle sequence costs no resident memory
    // (under mlockall, as the real-time loop runs, it is resident from the start).
    std::unique_ptr<double[]> pressure_pa;
    std::unique_ptr<double[]> voltage_v;
    std::size_t samples = 0;
    std::vector<Move> moves;      // capacity reserved up front
    std::size_t ripple_start = 0;  // samples [ripple_start, ripple_end) are the ripple hold
    std::size_t ripple_end = 0;
    std::size_t window = 1;       // the trailing mean that averages the ripple out
    double threshold_bar = 0.01;  // a change smaller than this is noise
    double noise_bar = 0.0;       // the transducer's own noise per sample, from the ripple hold
    int map_sweeps = 1;           // the map's sweeps up and down the range (two on a noisy signal)
    bool open_stop_done = false;  // the angle reference ran to its end
    double c1_bracket_close[2] = {0.0, 0.0};  // the breakaway bisection's last bracket, V
    double c1_bracket_open[2] = {0.0, 0.0};
};

class Sequence final : public control::Controller {
  public:
    Sequence(const CalibrateParams& p, double dt_s);

    std::string_view name() const override { return "calibrate"; }
    /// The supervisor's bumpless start: begins an armed run. A second call during a run (the
    /// supervisor stopped regulating in between) aborts it.
    void reset(double pressure_pa) override;
    double update(const control::ControlInput& in) override;
    control::ControllerTelemetry telemetry() const override { return {}; }

    /// The loop's thread: the next reset() starts a run (the record is cleared).
    void arm();
    /// The loop's thread: stops a run; the valve is left to the caller (0 V).
    void abort(AbortReason r);

    RunState state() const { return state_.load(std::memory_order_acquire); }
    /// How many runs arm() has begun: until it counts the one asked for, state() is the last
    /// run's (another thread's view).
    std::uint64_t runs_armed() const { return armed_runs_.load(std::memory_order_acquire); }
    Phase phase() const { return phase_.load(std::memory_order_relaxed); }
    double percent() const { return percent_.load(std::memory_order_relaxed); }
    double elapsed_s() const;
    AbortReason abort_reason() const { return reason_.load(std::memory_order_relaxed); }
    const Record& record() const { return rec_; }
    const CalibrateParams& params() const { return p_; }

  private:
    // The current operation: drive `u` until `drive_end`, then 0 V until `until`.
    void begin(double u_v, std::size_t drive_n, std::size_t hold_n, MoveKind kind);
    void next_op(std::size_t i);
    bool settle_first(std::size_t i);
    bool plan(std::size_t i);
    void enter(Phase ph, std::size_t i);
    bool plan_breakaway(std::size_t i, int dir);
    bool plan_fine(std::size_t i, int dir);
    Phase after_map(std::size_t i) const;
    bool plan_speed(std::size_t i);
    bool plan_map(std::size_t i);
    bool plan_stop(std::size_t i);
    bool plan_approach(std::size_t i);
    bool plan_back(std::size_t i);
    void open_ended(std::size_t i);
    void evaluate_last(std::size_t i);
    void finish(RunState s, AbortReason r);
    void update_percent(std::size_t i);
    bool check_limits(std::size_t i);

    double mean_bar(std::size_t i) const;  // trailing mean over the window, up to sample i
    std::size_t samples_for(double s) const;
    double pulse_s_for(int dir, double u_v, double p_bar) const;
    double room_bar(int dir, double p_bar) const;
    double probe_s_for(int dir, double p_bar) const;
    double c0_guess(int dir) const;
    double voltage_low(int dir) const;

    CalibrateParams p_;
    double dt_s_;
    Record rec_;
    std::unique_ptr<double[]> cum_;  // cum_[i] = sum of pressure_pa[0 .. i-1]
    std::size_t capacity_ = 0;
    control::RipplePeriod ripple_;

    std::atomic<RunState> state_{RunState::idle};
    std::atomic<Phase> phase_{Phase::idle};
    std::atomic<double> percent_{0.0};
    std::atomic<AbortReason> reason_{AbortReason::none};
    std::atomic<std::size_t> n_{0};
    std::atomic<std::uint64_t> armed_runs_{0};
    bool armed_ = false;
    int settle_waits_ = 0;        // holds added before the next probe, until the pressure is still
    double last_u_ = 0.0;         // the voltage held since the last update
    std::size_t ripple_start_ = 0;

    // The operation under way.
    double op_u_ = 0.0;
    std::size_t drive_end_ = 0, until_ = 0;
    bool open_ended_ = false;  // a drive that ends on a condition (stop, approach)
    bool evaluate_ = false;    // the finished operation was a move to judge
    double base_bar_ = 0.0;    // the pressure before it

    // Phase state.
    std::size_t phase_start_ = 0;
    int count_ = 0;            // probes, pulses or steps done in the phase
    double lo_v_ = 0.0, hi_v_ = 0.0;
    int going_ = 1;            // map: +1 up, -1 down
    bool second_sweep_ = false;   // map: on the second sweep, which ends ...
    double sweep_end_bar_ = 0.0;  // ... back where the first ended, ...
    bool sweep_turned_ = false;   // ... once it has turned at an end of the range
    int sweep_pulses_ = 0;        // its pulses so far
    int pairs_[2] = {0, 0};    // speed pulse pairs done: [closing, opening]
    bool fine_done_[2] = {false, false};
    int pair_dir_ = 1;
    std::size_t low_since_ = 0;  // open stop: when the pressure went
    bool low_seen_ = false;
    double stop_level_bar_ = 0.0;
    bool approach_pulsed_ = false;  // approach: pulses at voltage_max_v (a sticky valve)
    bool approach_ended_ = false;
    double approach_on_s_ = 0.0, approach_off_s_ = 0.0;

    // What the run has learnt so far, to size its next moves.
    double c1_v_[2] = {0.0, 0.0};  // [closing, opening]
    struct Rate {                 // least squares of r / sqrt(p) = a u + b, r in bar/s
        double n = 0, su = 0, sy = 0, suu = 0, suy = 0;
        double last_y = 0, last_u = 0;
        static constexpr int kKept = 8;  // the last pulses' own u and y, to size the next ones
        double pulse_u[kKept] = {}, pulse_y[kKept] = {};
        int pulses = 0;
    } rate_[2];
    double probe_rate_bar_s_[2] = {0.0, 0.0};  // the last breakaway probe that moved, |dp| / T
};

}  // namespace sprayd::calibrate

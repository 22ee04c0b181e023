// Modes and the safety functions that are always on (docs/PROTOCOL.md: modes and alarms),
// around a Controller.
//
// Pure logic stepped by the 1 kHz loop: no allocation, no I/O. The loop feeds it the reading
// and the operator's commands; it decides the motor voltage and the sections that may open.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

#include "control/boom_switch.hpp"
#include "control/controller.hpp"
#include "rate/rate.hpp"

namespace sprayd::control {

enum class Mode : std::uint8_t { off, manual, pressure, rate };
std::string_view mode_name(Mode m);
std::optional<Mode> parse_mode(std::string_view s);

enum class Alarm : std::uint8_t {
    overpressure,           // above the limit: the valve is driven open
    pressure_lost,          // no fresh reading from the transducer
    pressure_out_of_range,  // open circuit or short: a reading no transducer gives
    pressure_stuck,         // the reading does not change while the valve is driven
    too_fast,               // rate mode: the nozzles cannot give the rate at this speed
    too_slow,
    speed_fallback,  // the preferred speed source is lost: another one (or none) is used
    off_target,      // regulating, but the pressure stays far from the set-point
    plant_io,        // the plant's bus failed: the motor command or the pressure not sent/read
    count
};
inline constexpr std::size_t kAlarmCount = static_cast<std::size_t>(Alarm::count);
/// The safety alarms: shown (latched) after their condition has gone, until acknowledged, as a
/// console does. The others come and go with their condition.
bool is_safety_alarm(Alarm a);
std::string_view alarm_code(Alarm a);
std::string_view alarm_message(Alarm a);

struct SafetyParams {
    double overpressure_bar = 6.5;        // under the 7 bar relief valve
    double overpressure_clear_bar = 6.0;  // cleared below this ...
    double overpressure_clear_s = 0.1;    // ... for this long
    double open_voltage_v = 12.0;         // magnitude of the opening drive on overpressure
    double signal_min_bar = -0.5;         // a reading below is an open circuit
    double signal_max_bar = 12.0;         // a reading above is a short
    double signal_timeout_s = 0.02;       // no fresh reading this long: lost
    double stuck_s = 1.0;                 // unchanged this long while driven: stuck (0: off)
    double debounce_s = 0.01;             // a fault must last this long to count
    // Regulating, yet further than this from the set-point for this long: something the
    // controller cannot fix (blocked nozzles, a worn pump, a seized valve). 0 s: off.
    double off_target_pct = 10.0;
    double off_target_s = 5.0;
    // Sections that close (or the boom, in off) wait, while the valve is driven open, until the
    // boom can close without passing switch_limit_bar (0: off), at most switch_max_wait_s. The
    // pump's flow predicts the closed boom's pressure (docs/CONTROL.md: switching the boom).
    double switch_limit_bar = 6.0;
    double switch_max_wait_s = 1.5;
    double pump_flow_lpm = 220.0;
};

struct RegulationParams {
    double min_bar = 1.0;  // the nozzle's pressure range (rate mode clamps to it)
    double max_bar = 5.0;
    double regulation_off_below_kmh = 1.0;  // rate mode: hold the valve below this speed
    double sprayer_off_below_kmh = 0.5;     // rate mode: close the boom below this speed
    double speed_filter_s = 0.5;            // time constant of the speed the set-point follows
    double setpoint_rate_bar_s = 2.0;       // rate mode: the set-point moves at most this fast
    double jog_voltage_v = 12.0;
    double nudge_pct = 10.0;
};

struct SupervisorInput {
    double t_s = 0.0;
    double dt_s = 0.001;  // this period (longer after missed periods)
    double pressure_pa = 0.0;
    bool pressure_fresh = true;  // a new reading arrived this period
    double speed_kmh = 0.0;
    bool speed_valid = false;
    int nozzles_total = 0;
    int nozzles_for_sections = 0;  // open nozzles if the applied sections are open
    bool speed_fallback = false;   // the speed comes from a fallback source, or from none
    bool plant_ok = true;  // the plant's last read and last write succeeded (plant_io otherwise)
};

struct SupervisorOutput {
    double voltage_v = 0.0;
    std::uint32_t sections = 0;  // applied: the requested ones, none in off
    bool regulating = false;     // the controller is in charge this period
    double setpoint_pa = 0.0;    // the active set-point (pressure or from rate)
    double speed_filtered_kmh = 0.0;
    double actual_rate_lha = 0.0;  // what the measured pressure puts on the ground now
    double area_ha = 0.0;          // sprayed since start (the job)
    double volume_l = 0.0;
    bool switch_waiting = false;   // a closing section waits for the valve to open (sections:
                                   // still the old boom)
};

class Supervisor {
  public:
    Supervisor(const SafetyParams& s, const RegulationParams& r, const rate::NozzleRating& n);

    // Commands, applied by the loop between periods. Range checks are the caller's.
    void set_mode(Mode m);
    void set_pressure_setpoint(double bar) { setpoint_bar_ = bar; }
    void set_rate(double lha) { rate_lha_ = lha; }
    void set_sections(std::uint32_t mask) { sections_ = mask; }
    /// Manual mode: drive open (dir < 0) or closed (dir > 0) for `ms`.
    void jog(int dir, double ms, double now_s);
    void set_controller(Controller* c);
    /// The design the controllers run on ([design] or a calibration), reduced at `nozzles`
    /// (the whole boom): the boom switching's opening speed until a closure has shown it.
    void set_design(const model::ReducedParams& design, int nozzles);

    SupervisorOutput step(const SupervisorInput& in);

    Mode mode() const { return mode_; }
    double pressure_setpoint_bar() const { return setpoint_bar_; }
    double rate_lha() const { return rate_lha_; }
    std::uint32_t sections() const { return sections_; }
    /// The alarms whose condition holds now (what the safety functions act on).
    std::uint32_t alarms() const { return alarms_; }
    /// What the operator is shown: the active alarms and the safety alarms latched since,
    /// until acknowledge().
    std::uint32_t shown_alarms() const { return alarms_ | latched_; }
    /// Latched safety alarms that are not active (and so would be gone but for the latch).
    std::uint32_t latched_alarms() const { return latched_ & ~alarms_; }
    /// The operator has seen them: latched alarms whose condition has gone are cleared; an
    /// alarm still active stays (and latches again).
    void acknowledge() { latched_ &= alarms_; }
    bool alarm(Alarm a) const { return (alarms_ >> static_cast<unsigned>(a)) & 1u; }
    /// When each active alarm was raised (loop time).
    double alarm_since(Alarm a) const { return since_[static_cast<std::size_t>(a)]; }
    const RegulationParams& regulation() const { return reg_; }
    /// A closure waits for the regulating valve: the reading it waits for, 0 when none waits.
    double switch_gate_bar() const { return boom_.gate_bar(); }
    /// The boom switching's opening speed of the valve (the design's until a closure showed it).
    double switch_open_speed() const { return boom_.learnt_speed(); }
    bool switch_speed_learnt() const { return boom_.learnt(); }

  private:
    void raise(Alarm a, bool on, double t);
    bool signal_ok(const SupervisorInput& in);

    SafetyParams safe_;
    RegulationParams reg_;
    rate::NozzleRating nozzle_;
    Controller* controller_ = nullptr;
    BoomSwitch boom_;
    Mode mode_ = Mode::off;
    double setpoint_bar_ = 2.0;
    double rate_lha_ = 200.0;
    std::uint32_t sections_ = 0;
    std::uint32_t alarms_ = 0;
    std::uint32_t latched_ = 0;  // safety alarms raised since the last acknowledge()
    std::array<double, kAlarmCount> since_{};
    bool was_regulating_ = false;
    double jog_until_s_ = -1.0;
    int jog_dir_ = 0;
    double last_voltage_ = 0.0;
    double v_filt_kmh_ = 0.0;
    double rate_sp_bar_ = -1.0;   // the rate-limited rate-mode set-point; < 0: not yet set
    double off_filt_bar_ = -1.0;  // the pressure through a 0.1 s lag, for off_target
    double off_since_s_ = -1.0;
    double area_m2_ = 0.0;
    double volume_l_ = 0.0;

    // Signal supervision.
    double last_fresh_s_ = 0.0;
    bool range_bad_ = false;
    double bad_since_s_ = -1.0;
    double last_raw_ = 0.0;
    double last_change_s_ = 0.0;
    double driven_s_since_change_ = 0.0;
    double over_since_s_ = -1.0;
    double under_since_s_ = -1.0;
    double last_t_ = 0.0;
    bool started_ = false;
};

}  // namespace sprayd::control

// When the boom's section valves switch, relative to the regulating valve.
//
// With fewer nozzles open the same valve angle gives a higher pressure (map (20): alpha, beta
// and gamma scale with R_n, Table I). The section valves close at once; the regulating valve
// acts on the boom only after the mount's delay. A section that closes at a high pressure
// therefore takes the boom past the overpressure limit whoever regulates. BoomSwitch holds a
// closing section open while the regulating valve is driven open towards the angle of the
// set-point with the new nozzles (a pre-move), and closes it once the boom shows a pressure from
// which the closure cannot pass `limit_bar`; sections that open switch at once. Pure logic,
// stepped every period: no allocation, no I/O.
#pragma once

#include <array>
#include <cstdint>

#include "model/plant_params.hpp"
#include "rate/rate.hpp"

namespace sprayd::control {

struct BoomSwitchParams {
    double limit_bar = 6.0;        // a closure may take the boom at most this high (0: off)
    double max_wait_s = 1.5;       // a closing section waits at most this long
    double pump_flow_lpm = 220.0;  // the pump's flow into the circuit (lower: the safe side)
    // How fast the return's resistance falls while the valve is driven open, until a closure has
    // shown it (0: none; then the first drive goes on until the boom shows it).
    double prior_speed = 0.0;
};

/// A design's opening speed of the return's resistance at `voltage_v`: K_m (u - c0) (16)-(17)
/// through (19), whose slope per degree is R_n / (gamma - beta/alpha) of the map (20) (Table I)
/// for the nozzles the design was reduced at: `nozzles` of rating `n`, the whole boom (Table II:
/// 48 of the default rating; a calibration's map is measured with the whole boom open).
double design_open_speed(double voltage_v, const model::ReducedParams& design, int nozzles,
                         const rate::NozzleRating& n);
/// Table II's (the built-in design on 48 nozzles of the default rating).
double design_open_speed(double voltage_v);

/// The pressure the boom reaches, at the same valve angle, when `closing` nozzles of a boom
/// that reads `pressure_bar` close: the pump's flow that went through them goes through the
/// return. With one nozzle's conductance k = q_ref / sqrt(p_ref) and the pump's flow Q,
/// sqrt(p') = Q sqrt(p) / (Q - closing k sqrt(p)). Infinite where the return cannot take it.
double pressure_after_closing_bar(double pressure_bar, int closing, double pump_flow_lpm,
                                  const rate::NozzleRating& n);
/// The highest reading from which `closing` nozzles can close without passing `limit_bar`.
double closing_gate_bar(double limit_bar, int closing, double pump_flow_lpm,
                        const rate::NozzleRating& n);
/// The return valve's resistance f = sqrt(p) / q_return (19), linear in its angle, where the
/// boom reads `pressure_bar` with `open` nozzles: q_return = Q - open k sqrt(p). Infinite where
/// the nozzles would take the whole flow.
double return_resistance(double pressure_bar, int open, double pump_flow_lpm,
                         const rate::NozzleRating& n);

class BoomSwitch {
  public:
    BoomSwitch(const BoomSwitchParams& p, const rate::NozzleRating& n);

    struct Decision {
        std::uint32_t sections = 0;  // the section valves' mask this period
        int nozzles = 0;             // the nozzles it opens
        bool waiting = false;        // a closure waits for the regulating valve
        bool open_valve = false;     // ... which is to be driven open this period
    };

    /// `target`: the mask the supervisor would apply now, `target_nozzles` its open nozzles,
    /// `setpoint_bar` the pressure it is to regulate to with them (0: none, as in off);
    /// `pressure_bar` this period's reading, `signal_ok` whether it can be believed.
    Decision step(double t_s, double pressure_bar, bool signal_ok, std::uint32_t target,
                  int target_nozzles, double setpoint_bar);

    bool waiting() const { return waiting_; }
    /// The reading the waiting closure is waiting for (0 when none waits).
    double gate_bar() const { return waiting_ ? gate_bar_ : 0.0; }
    /// The valve's speed as the boom showed it, in resistance per second while driven open
    /// (the prior until a closure has shown it).
    double learnt_speed() const { return speed_; }
    bool learnt() const { return learnt_; }
    /// A new prior (the design in use changed): taken where no closure has shown the valve yet;
    /// what the boom showed of this valve is kept.
    void set_prior_speed(double speed) {
        p_.prior_speed = speed;
        if (!learnt_) speed_ = speed;
    }

  private:
    struct Window {
        double peak_bar;  // the highest reading of the last ripple period
        double mean_bar;  // the mean reading of the same period
    };
    Window window(double t_s, double pressure_bar);
    /// The window's mean `ago_s` before the newest reading (the oldest kept if none is as old).
    double mean_ago(double t_s, double ago_s) const;
    void start_drive(double t_s, double f_now);
    bool drive(double t_s, double f_seen, double f_aim);
    void apply(std::uint32_t target, int target_nozzles);

    BoomSwitchParams p_;
    rate::NozzleRating nozzle_;
    std::uint32_t applied_ = 0;
    int applied_nozzles_ = 0;
    bool waiting_ = false;
    double wait_since_s_ = 0.0;
    double gate_bar_ = 0.0;
    // The pre-move: driven open from resistance f0 at t0 until, at the valve's speed, it has
    // reached the aim; then held, and driven again if the boom settles short of the gate.
    bool driving_ = false;
    double drive_t0_s_ = 0.0;
    double drive_f0_ = 0.0;
    double stop_s_ = -1.0;      // when the drive was last stopped (< 0: not stopped)
    double shown_s_ = -1.0;     // when the boom first showed this drive (< 0: not yet) ...
    double shown_f_ = 0.0;      // ... at this resistance
    double speed_ = 0.0;        // resistance per second at the opening drive (the prior) ...
    bool learnt_ = false;       // ... or learnt from a closure the boom showed
    double seen_after_s_ = 0.0; // learnt: how long after a drive starts the boom shows it
    double drive_speed_ = 0.0;  // the fastest fall the boom has shown of this drive
    // The last readings (1 kHz: 256 ms), for the peak over the slowest pump's ripple period
    // (80 ms, so that a trough of the ripple lets no closure through) and the mean.
    static constexpr std::size_t kSamples = 256;
    std::array<double, kSamples> t_{};
    std::array<double, kSamples> bar_{};
    std::array<double, kSamples> mean_{};  // the window's mean at each reading
    std::size_t next_ = 0;
    std::size_t count_ = 0;
};

}  // namespace sprayd::control

// The controller side of the 1 kHz loop: measured pressure and set-point in, motor voltage out.
//
// A controller keeps its own state (observer, integrators, history buffers) and allocates it in
// its constructor or configure step; update() must be real-time safe: no allocation, no locks,
// no I/O, bounded time.
#pragma once

#include <string_view>

namespace sprayd::control {

struct ControlInput {
    double dt_s = 0.001;       // the control period (the zero-order hold)
    double pressure_pa = 0.0;  // measured at the boom (gauge)
    double setpoint_pa = 0.0;  // desired pressure p_d
    int nozzles_open = 0;      // told in the same cycle the boom switches
    int nozzles_total = 0;
    double t_s = -1.0;  // the loop's time at this period; < 0: not told (then no period is
                        // known to follow the one before)
};

/// What a controller reports about itself for status displays and logs.
struct ControllerTelemetry {
    double valve_deg_est = 0.0;     // its estimate of the valve angle x1-hat
    double valve_deg_target = 0.0;  // the angle it is driving to (x-hat_d)
    double surface = 0.0;           // its sliding variable or error, in its own units
};

/// The gains an operator tunes at run time (status.gains, the request set_gains): the observer
/// gain E (21), the attraction rate a (28) and the delay estimate h-hat.
struct Gains {
    double E = 0.0;
    double a = 0.0;
    double hhat_s = 0.0;
};

class Controller {
  public:
    virtual ~Controller() = default;
    virtual std::string_view name() const = 0;

    /// Starts from a plant at rest that reads `pressure_pa`: the state is set so that the first
    /// update() continues smoothly (a bumpless start). Real-time safe.
    virtual void reset(double pressure_pa) = 0;

    /// One control period. Returns the motor voltage to hold until the next call.
    /// Must be real-time safe.
    virtual double update(const ControlInput& in) = 0;

    virtual ControllerTelemetry telemetry() const = 0;

    /// A period in which this controller was not in charge: `voltage_v` is what the valve was
    /// actually given (the supervisor driving it open on overpressure, the operator's jog in
    /// manual mode, 0 V while the valve holds), `in` that period's reading. A controller that
    /// estimates the valve follows it, so that its estimate, and what it learns after, are of
    /// the valve as it was really driven. Called instead of update(), every such period.
    /// Real-time safe. The default ignores it.
    virtual void follow(double voltage_v, const ControlInput& in) {
        (void)voltage_v;
        (void)in;
    }

    /// Takes the operator's gains between periods where this controller has operator-tuned
    /// gains, and says whether it did (a controller with fixed gains changes nothing).
    /// Real-time safe; the caller has checked the bounds.
    virtual bool set_gains(const Gains&) { return false; }
};

}  // namespace sprayd::control

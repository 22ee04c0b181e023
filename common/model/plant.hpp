// What a controller or a test bench sees of a sprayer circuit: one interface for the full
// evaluation model and the reduced model.
#pragma once

namespace sprayd::model {

class Plant {
  public:
    virtual ~Plant() = default;
    /// Advances by `dt_s` with the motor voltage held (zero-order hold). Real-time safe.
    virtual void step(double voltage_v, double dt_s) = 0;
    /// What the transducer reads (with noise where the plant has some), Pa gauge.
    virtual double measured_pressure_pa() const = 0;
    /// The valve angle itself (not delayed), degrees.
    virtual double valve_deg() const = 0;
    /// The open nozzle count: a live input.
    virtual void set_nozzles_open(int n) = 0;
    virtual int nozzles_open() const = 0;
    /// All the nozzles of the boom (0 where the plant does not model nozzles).
    virtual int nozzles_total() const = 0;
    virtual double time_s() const = 0;
    /// Puts the plant at rest in steady state with the valve at `valve_deg`.
    virtual void reset_steady(double valve_deg) = 0;
    /// The valve angle whose steady state gives `pressure_pa` with the current nozzles.
    virtual double steady_angle_deg(double pressure_pa) const = 0;
};

}  // namespace sprayd::model

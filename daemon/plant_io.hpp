// What the real-time loop reads from and writes to the sprayer: one small interface for the
// simulated sprayer and for the real one on CAN. read(), write() and nozzles_for() must be
// real-time safe.
#pragma once

#include <cstdint>
#include <string_view>

namespace sprayd::daemon {

struct PlantReading {
    double pressure_pa = 0.0;
    bool pressure_fresh = false;  // a new transducer reading arrived since the last read()
    double speed_kmh = 0.0;       // the sim scenario's speed (until the speed inputs exist)
    bool speed_valid = false;
    bool section_request = false;  // the scenario switches sections now ...
    std::uint32_t sections = 0;    // ... to these
    double stall_s = 0.0;          // test hook: the loop stalls this long (fault rt_stall)
};

class PlantIo {
  public:
    virtual ~PlantIo() = default;
    virtual std::string_view name() const = 0;
    /// The reading for the period that starts at loop time `t_s`.
    virtual void read(double t_s, PlantReading& r) = 0;
    /// Holds `voltage_v` on the motor and `sections` open over the next `dt_s`.
    virtual void write(double t_s, double dt_s, double voltage_v, std::uint32_t sections) = 0;
    /// Open nozzles when `sections` are open.
    virtual int nozzles_for(std::uint32_t sections) const = 0;
    virtual int nozzles_total() const = 0;
    /// The valve angle where the plant knows it (the simulation), NaN otherwise.
    virtual double true_valve_deg() const = 0;
};

}  // namespace sprayd::daemon

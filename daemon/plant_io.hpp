// What the real-time loop reads from and writes to the sprayer: one small interface for the
// simulated sprayer and for the real one on CAN. read(), write() and nozzles_for() must be
// real-time safe. read() and write() say when they failed, as ros2_control's hardware
// interfaces do: the loop then stops regulating (daemon/rt_loop.cpp).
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

/// What one read() or write() could not do.
enum class PlantFault : std::uint8_t {
    none,
    receive,        // reading the bus failed (an error other than "nothing more")
    end_of_stream,  // the bus socket reached its end
    motor_send,     // the motor driver's frame was not sent
    sections_send,  // the section valves' frame was not sent
};
std::string_view plant_fault_text(PlantFault f);

struct PlantStatus {
    PlantFault fault = PlantFault::none;
    int error = 0;  // the errno, 0 where there is none (a short send, the end of the stream)
    bool ok() const { return fault == PlantFault::none; }
};

class PlantIo {
  public:
    virtual ~PlantIo() = default;
    virtual std::string_view name() const = 0;
    /// The reading for the period that starts at loop time `t_s`.
    [[nodiscard]] virtual PlantStatus read(double t_s, PlantReading& r) = 0;
    /// Holds `voltage_v` on the motor and `sections` open over the next `dt_s`.
    [[nodiscard]] virtual PlantStatus write(double t_s, double dt_s, double voltage_v,
                                            std::uint32_t sections) = 0;
    /// Open nozzles when `sections` are open.
    virtual int nozzles_for(std::uint32_t sections) const = 0;
    virtual int nozzles_total() const = 0;
    /// The valve angle where the plant knows it (the simulation), NaN otherwise.
    virtual double true_valve_deg() const = 0;
    /// Whether read() gives a speed at all (the simulated sprayer's scenario may give none).
    virtual bool gives_speed() const { return false; }
};

inline std::string_view plant_fault_text(PlantFault f) {
    switch (f) {
        case PlantFault::none:
            return "none";
        case PlantFault::receive:
            return "reading the bus failed";
        case PlantFault::end_of_stream:
            return "the bus socket was closed";
        case PlantFault::motor_send:
            return "the motor command was not sent";
        case PlantFault::sections_send:
            return "the section valves' command was not sent";
    }
    return "unknown";
}

}  // namespace sprayd::daemon

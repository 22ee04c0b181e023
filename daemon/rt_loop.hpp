// The 1 kHz loop: read -> update -> write, on its own real-time thread.
//
// The period is kept with clock_nanosleep(TIMER_ABSTIME) on CLOCK_MONOTONIC; a late wake-up
// is measured into a histogram, and whole periods that were missed are counted and skipped
// (never run back to back to catch up). Commands come in and samples and events go out
// through wait-free single-producer/single-consumer queues: the loop never waits for a client,
// the disk or the network, never allocates and never logs.
#pragma once

#include <array>
#include <atomic>
#include <boost/lockfree/spsc_queue.hpp>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "calibrate/sequence.hpp"
#include "control/controller.hpp"
#include "control/supervisor.hpp"
#include "plant_io.hpp"
#include "speed/selector.hpp"
#include "speed_source.hpp"

namespace sprayd::daemon {

struct RtCommand {
    enum class Kind : std::uint8_t {
        set_mode,        // i = Mode
        set_pressure,    // a = bar
        set_rate,        // a = L/ha
        set_sections,    // i = mask
        jog,             // i = direction (+1 close, -1 open), a = ms
        set_gains,       // a = E, b = a, c = h-hat
        set_controller,  // i = index
        set_speed,       // a = km/h for the fixed speed source
        acknowledge,     // the operator has seen the latched safety alarms
        calibrate_start,  // i = the sections to open (docs/CALIBRATE.md)
        calibrate_abort,  // i = calibrate::AbortReason
    };
    Kind kind = Kind::set_mode;
    std::uint32_t i = 0;
    double a = 0.0, b = 0.0, c = 0.0;
};

/// One period as the loop saw it.
struct RtSample {
    std::uint64_t cycle = 0;
    double t_s = 0.0;
    double pressure_pa = 0.0;
    double setpoint_pa = 0.0;
    double speed_kmh = 0.0;
    bool speed_valid = false;
    double valve_deg_est = 0.0;
    double valve_deg_true = 0.0;  // NaN where the plant does not know it
    double voltage_v = 0.0;
    control::Mode mode = control::Mode::off;
    std::uint32_t sections_requested = 0;
    std::uint32_t sections_applied = 0;
    int nozzles_open = 0;
    std::uint32_t alarms = 0;          // shown: active, and latched safety alarms
    std::uint32_t latched_alarms = 0;  // of those, latched ones no longer active
    bool regulating = false;
    double setpoint_bar = 0.0;  // the operator's pressure set-point
    double rate_lha = 0.0;      // the operator's target rate
    std::uint8_t controller = 0;
    std::uint8_t speed_source = kNoSpeedSource;  // a speed::Source, or none
    double speed_filtered_kmh = 0.0;
    double actual_rate_lha = 0.0;
    double area_ha = 0.0;
    double volume_l = 0.0;
    static constexpr std::uint8_t kNoSpeedSource = 0xFF;
};

struct RtEvent {
    enum class Kind : std::uint8_t {
        alarm_raised,
        alarm_cleared,
        sections_by_scenario,
        speed_source_changed,  // value = the new speed::Source, or 0xFF for none
    };
    Kind kind = Kind::alarm_raised;
    control::Alarm alarm = control::Alarm::overpressure;
    std::uint32_t value = 0;
    double t_s = 0.0;
};

/// Wake-up latency in microseconds: 1 us bins to 2 ms, 100 us bins to 102 ms, one overflow bin.
class LatencyHistogram {
  public:
    void record(std::int64_t us);
    struct Summary {
        double p50, p99, p999, max;
        std::uint64_t count;
    };
    Summary summary() const;

  private:
    static constexpr int kFine = 2000;
    static constexpr int kCoarse = 1000;
    std::array<std::atomic<std::uint32_t>, kFine + kCoarse + 1> bins_{};
    std::atomic<std::uint64_t> count_{0};
    std::atomic<std::int64_t> max_us_{0};
};

struct RtOptions {
    double period_s = 0.001;
    bool realtime = true;  // SCHED_FIFO and mlockall where permitted
    int priority = 80;
    bool lock_memory = true;
    /// Events the io thread may fall behind by (allocated once, before the loop starts).
    std::size_t event_queue = 1024;
};

class RtLoop {
  public:
    RtLoop(const RtOptions& o, PlantIo& io, control::Supervisor& sup,
           std::vector<std::unique_ptr<control::Controller>> controllers, std::size_t active,
           const speed::SelectorParams& speed = sim_speed());
    /// The simulated sprayer's speed, then a typed one: the default for tests and the demo.
    static speed::SelectorParams sim_speed() {
        return {{{speed::Source::sim, 0.5}, {speed::Source::fixed, 1e9}}, 5.0};
    }
    ~RtLoop();
    RtLoop(const RtLoop&) = delete;
    RtLoop& operator=(const RtLoop&) = delete;

    void start();
    /// Ends the loop and leaves the plant safe: motor off (the valve holds), sections closed.
    void stop();

    /// From the one producer thread (the server). False when the queue is full.
    bool push_command(const RtCommand& c) { return commands_.push(c); }
    template <class F>
    std::size_t drain_samples(F&& f) {
        return samples_.consume_all(f);
    }
    template <class F>
    std::size_t drain_events(F&& f) {
        return events_.consume_all(f);
    }

    std::uint64_t heartbeat() const { return heartbeat_.load(std::memory_order_relaxed); }
    std::uint64_t overruns() const { return overruns_.load(std::memory_order_relaxed); }
    std::uint64_t samples_dropped() const { return dropped_.load(std::memory_order_relaxed); }
    /// Events that found the queue full: alarm transitions, scenario sections, speed-source
    /// changes. An alarm whose transition was lost is told again, as the supervisor has it now,
    /// in the first period the queue has room, so the history's alarm table comes right again.
    std::uint64_t events_dropped() const {
        return events_dropped_.load(std::memory_order_relaxed);
    }
    const LatencyHistogram& latency() const { return latency_; }
    double period_s() const { return opt_.period_s; }
    /// Set once the thread has started: what real-time features it could not get.
    std::string startup_warnings() const;
    bool running() const { return running_.load(); }
    const std::vector<std::unique_ptr<control::Controller>>& controllers() const {
        return controllers_;
    }

    /// The speed source that feeds `which`, or null.
    const SpeedSource* speed_source(speed::Source which) const {
        return speed_sources_.at(static_cast<std::size_t>(which));
    }
    /// Adds the speed source that feeds `which` (call before start()); null removes it.
    void set_speed_source(speed::Source which, SpeedSource* s) {
        speed_sources_.at(static_cast<std::size_t>(which)) = s;
    }

    /// Periods in which the plant I/O failed (read or write), and the newest failure. While
    /// it fails plant_io is raised and regulation stops, the motor held at 0 V; a bus that
    /// cannot be read gives no fresh pressure, and pressure_lost follows.
    std::uint64_t plant_failures() const { return plant_failures_.load(std::memory_order_relaxed); }
    PlantStatus last_plant_failure() const {
        const std::uint64_t v = last_failure_.load(std::memory_order_relaxed);
        return {static_cast<PlantFault>(v >> 32), static_cast<int>(v & 0xFFFFFFFFu)};
    }

    /// One period, for tests that step the loop by hand (no thread, no sleeping).
    void step_once();

    /// The commissioning sequence the calibrate_* commands run (call before start()); it
    /// drives the valve as the controller while it runs, the supervisor above it
    /// (daemon/calibration_rt.cpp).
    void set_calibration(calibrate::Sequence* s) { calib_ = s; }
    calibrate::Sequence* calibration() const { return calib_; }

    /// From the io thread: a new set of controllers (the names and order of the running one)
    /// built on a new design, which the loop takes over in the first period the mode is off and
    /// no calibration runs; an offer not yet taken is replaced (and freed here). The operator's
    /// gains the loop was given go to the new set, and the design (reduced at `nozzles`, the
    /// whole boom) to the supervisor's boom switching when the set is taken. Returns the offer's
    /// number (from 1). daemon/calibration_rt.cpp.
    std::uint64_t offer_controllers(std::vector<std::unique_ptr<control::Controller>> set,
                                    const model::ReducedParams& design, int nozzles);
    /// The number of the last offered set the loop has taken over (0: none).
    std::uint64_t controllers_taken() const {
        return set_taken_.load(std::memory_order_acquire);
    }
    /// From the io thread: frees the set the loop gave back (never freed on the loop).
    void free_retired_controllers();

  private:
    void run();
    void cycle(double t_s, double dt_s);
    void apply(const RtCommand& c, double t_s);
    void poll_speed(double t_s, const PlantReading& r);
    void stall(double s);
    void note_plant(const PlantStatus& st);
    void push_alarm_events(double t_s);
    void push_sample(double t_s, const PlantReading& r, const speed::Selection& sel,
                     const control::SupervisorOutput& out, int nozzles_open);

    RtOptions opt_;
    PlantIo& io_;
    control::Supervisor& sup_;
    std::vector<std::unique_ptr<control::Controller>> controllers_;
    std::size_t active_;
    static constexpr std::size_t kCommandQueue = 256;  // commands a period takes at most
    boost::lockfree::spsc_queue<RtCommand, boost::lockfree::capacity<kCommandQueue>> commands_;
    boost::lockfree::spsc_queue<RtSample, boost::lockfree::capacity<8192>> samples_;
    boost::lockfree::spsc_queue<RtEvent> events_;  // sized from RtOptions::event_queue
    void push_state_events(double t_s, bool sections_changed, const speed::Selection& sel);
    LatencyHistogram latency_;
    std::atomic<std::uint64_t> heartbeat_{0}, overruns_{0}, dropped_{0}, events_dropped_{0};
    std::atomic<bool> running_{false};
    std::atomic<bool> no_fifo_{false}, no_mlock_{false};
    std::thread thread_;
    std::uint64_t cycle_ = 0;
    std::uint32_t last_alarms_ = 0;  // the supervisor's alarms in the previous period
    std::uint32_t told_alarms_ = 0;  // the alarms as the queued events have told them
    std::uint32_t told_source_ = RtSample::kNoSpeedSource;  // the source as last told
    bool sections_untold_ = false;      // the scenario switched sections; not told yet
    bool source_known_ = false;         // told_source_ holds the first period's source
    speed::Selector speed_;
    speed::Readings speed_readings_{};
    std::array<SpeedSource*, speed::kSourceCount> speed_sources_{};
    std::atomic<bool> stopping_{false};
    std::atomic<std::uint64_t> plant_failures_{0}, last_failure_{0};
    bool plant_failed_ = false;  // the last read or write failed
    double last_t_ = 0.0;

    // The commissioning sequence (daemon/calibration_rt.cpp).
    void calibration_command(const RtCommand& c);
    void calibration_cycle(const PlantReading& r);
    void end_calibration();
    calibrate::Sequence* calib_ = nullptr;
    bool calibrating_ = false;
    std::uint32_t saved_sections_ = 0;
    double saved_setpoint_bar_ = 0.0;

    // A calibration applied while sprayd runs (daemon/calibration_rt.cpp).
    struct ControllerSet {
        std::vector<std::unique_ptr<control::Controller>> all;
        std::uint64_t number = 0;
        model::ReducedParams design;  // what `all` runs on, for Supervisor::set_design
        int nozzles = 0;
    };
    void take_offered_controllers();
    std::atomic<ControllerSet*> offered_{nullptr}, retired_{nullptr};
    std::atomic<std::uint64_t> set_taken_{0};
    std::uint64_t sets_offered_ = 0;  // the io thread's
    control::Gains gains_{};  // the last set_gains the loop applied
    bool gains_told_ = false;
};

}  // namespace sprayd::daemon

#include "rt_loop.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>

namespace sprayd::daemon {

namespace {
constexpr std::int64_t kNsPerS = 1'000'000'000;

std::int64_t to_ns(const timespec& t) {
    return t.tv_sec * kNsPerS + t.tv_nsec;
}
timespec from_ns(std::int64_t ns) {
    timespec t{};
    t.tv_sec = static_cast<time_t>(ns / kNsPerS);
    t.tv_nsec = static_cast<long>(ns % kNsPerS);
    return t;
}
std::int64_t now_ns() {
    timespec t{};
    clock_gettime(CLOCK_MONOTONIC, &t);
    return to_ns(t);
}

// Touch the stack the loop will use so that no page fault happens inside a period.
[[gnu::noinline]] void prefault_stack() {
    volatile unsigned char buf[256 * 1024];
    for (std::size_t i = 0; i < sizeof buf; i += 4096)
        buf[i] = 0;
}
}  // namespace

void LatencyHistogram::record(std::int64_t us) {
    if (us < 0) us = 0;
    std::size_t bin;
    if (us < kFine)
        bin = static_cast<std::size_t>(us);
    else if (us < kFine + kCoarse * 100)
        bin = static_cast<std::size_t>(kFine + (us - kFine) / 100);
    else
        bin = kFine + kCoarse;
    bins_[bin].fetch_add(1, std::memory_order_relaxed);
    count_.fetch_add(1, std::memory_order_relaxed);
    std::int64_t m = max_us_.load(std::memory_order_relaxed);
    while (us > m && !max_us_.compare_exchange_weak(m, us, std::memory_order_relaxed)) {
    }
}

LatencyHistogram::Summary LatencyHistogram::summary() const {
    Summary s{0, 0, 0, 0, 0};
    std::uint64_t total = 0;
    for (const auto& b : bins_)
        total += b.load(std::memory_order_relaxed);
    s.count = total;
    s.max = static_cast<double>(max_us_.load(std::memory_order_relaxed));
    if (total == 0) return s;
    auto value_of = [](std::size_t bin) {
        if (bin < kFine) return static_cast<double>(bin);
        return static_cast<double>(kFine) + static_cast<double>(bin - kFine) * 100.0;
    };
    const double want[3] = {0.5, 0.99, 0.999};
    double* out[3] = {&s.p50, &s.p99, &s.p999};
    for (int q = 0; q < 3; ++q) {
        const auto target =
            static_cast<std::uint64_t>(std::ceil(want[q] * static_cast<double>(total)));
        std::uint64_t acc = 0;
        for (std::size_t i = 0; i < bins_.size(); ++i) {
            acc += bins_[i].load(std::memory_order_relaxed);
            if (acc >= target) {
                *out[q] = std::min(value_of(i), s.max);
                break;
            }
        }
    }
    return s;
}

RtLoop::RtLoop(const RtOptions& o, PlantIo& io, control::Supervisor& sup,
               std::vector<std::unique_ptr<control::Controller>> controllers, std::size_t active,
               const speed::SelectorParams& speed)
    : opt_(o),
      io_(io),
      sup_(sup),
      controllers_(std::move(controllers)),
      active_(active),
      events_(o.event_queue),
      speed_(speed) {
    sup_.set_controller(controllers_.at(active_).get());
}

RtLoop::~RtLoop() {
    stop();
    delete offered_.exchange(nullptr);
    delete retired_.exchange(nullptr);
}

std::string RtLoop::startup_warnings() const {
    std::string w;
    if (no_fifo_)
        w += "SCHED_FIFO at priority " + std::to_string(opt_.priority) +
             " not permitted: the loop runs at normal priority (give sprayd CAP_SYS_NICE or run "
             "it from its systemd unit). ";
    if (no_mlock_)
        w += "mlockall not permitted: memory may be paged out (give sprayd CAP_IPC_LOCK or a "
             "higher RLIMIT_MEMLOCK). ";
    return w;
}

void RtLoop::start() {
    if (running_) return;
    running_ = true;
    thread_ = std::thread([this] { run(); });
}

void RtLoop::stop() {
    stopping_ = true;  // ends a stall (the rt_stall test hook) at once
    if (!running_.exchange(false)) return;
    if (thread_.joinable()) thread_.join();
    // Safe state: the motor stops (the ball holds by its own friction), sections close. A
    // failure here is counted; the motor driver's own timeout is what is left.
    note_plant(io_.write(last_t_, opt_.period_s, 0.0, 0u));
}

void RtLoop::run() {
    // Signals are the io thread's business; the loop is never interrupted by one (the faults
    // that the thread itself causes stay deliverable).
    sigset_t block;
    sigfillset(&block);
    for (int sync : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGTRAP, SIGABRT, SIGSYS})
        sigdelset(&block, sync);
    pthread_sigmask(SIG_BLOCK, &block, nullptr);
    if (opt_.realtime) {
        if (opt_.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) no_mlock_ = true;
        sched_param sp{};
        sp.sched_priority = opt_.priority;
        if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0) no_fifo_ = true;
    }
    prefault_stack();
    const auto period_ns = static_cast<std::int64_t>(std::llround(opt_.period_s * 1e9));
    std::int64_t next = now_ns();
    while (running_.load(std::memory_order_relaxed)) {
        next += period_ns;
        const timespec ts = from_ns(next);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
        const std::int64_t late = now_ns() - next;
        latency_.record(late / 1000);
        std::uint64_t missed = 0;
        if (late >= period_ns) {
            // Whole periods were missed: count them, skip them, keep the phase.
            missed = static_cast<std::uint64_t>(late / period_ns);
            next += static_cast<std::int64_t>(missed) * period_ns;
            overruns_.fetch_add(missed, std::memory_order_relaxed);
        }
        cycle_ += missed;
        const double dt = opt_.period_s * static_cast<double>(missed + 1);
        cycle(static_cast<double>(cycle_) * opt_.period_s, dt);
        ++cycle_;
    }
}

void RtLoop::step_once() {
    cycle(static_cast<double>(cycle_) * opt_.period_s, opt_.period_s);
    ++cycle_;
}

void RtLoop::apply(const RtCommand& c, double t_s) {
    using K = RtCommand::Kind;
    switch (c.kind) {
        case K::set_mode:
            sup_.set_mode(static_cast<control::Mode>(c.i));
            break;
        case K::set_pressure:
            sup_.set_pressure_setpoint(c.a);
            break;
        case K::set_rate:
            sup_.set_rate(c.a);
            break;
        case K::set_sections:
            sup_.set_sections(c.i);
            break;
        case K::jog:
            sup_.jog(c.i == 1 ? 1 : -1, c.a, t_s);
            break;
        case K::set_gains:
            // Every controller that takes the operator's gains gets them, active or not.
            for (auto& ctl : controllers_)
                ctl->set_gains({c.a, c.b, c.c});
            gains_ = {c.a, c.b, c.c};  // for a set of controllers taken over later
            gains_told_ = true;
            break;
        case K::acknowledge:
            sup_.acknowledge();
            break;
        case K::set_speed:
            speed_readings_[static_cast<std::size_t>(speed::Source::fixed)] = {t_s, c.a, true};
            break;
        case K::calibrate_start:
        case K::calibrate_abort:
            calibration_command(c);
            break;
        case K::set_controller:
            if (c.i < controllers_.size()) {
                active_ = c.i;
                sup_.set_controller(controllers_[active_].get());
            }
            break;
    }
}

void RtLoop::stall(double s) {
    // Test hook: the loop hangs, as a stuck driver call would (the watchdog must notice), yet
    // stop() ends it within 10 ms whatever its length.
    const auto until = now_ns() + static_cast<std::int64_t>(std::min(s, 1e9) * 1e9);
    while (!stopping_.load(std::memory_order_relaxed)) {
        const std::int64_t left = until - now_ns();
        if (left <= 0) break;
        const timespec ts = from_ns(std::min<std::int64_t>(left, 10'000'000));
        nanosleep(&ts, nullptr);
    }
}

void RtLoop::note_plant(const PlantStatus& st) {
    if (st.ok()) return;
    plant_failures_.fetch_add(1, std::memory_order_relaxed);
    last_failure_.store(
        (static_cast<std::uint64_t>(st.fault) << 32) | static_cast<std::uint32_t>(st.error),
        std::memory_order_relaxed);
}

void RtLoop::poll_speed(double t_s, const PlantReading& r) {
    // The newest reading of every source; the selector chooses by the configured order.
    if (r.speed_valid)
        speed_readings_[static_cast<std::size_t>(speed::Source::sim)] = {t_s, r.speed_kmh, true};
    for (std::size_t i = 0; i < speed_sources_.size(); ++i)
        if (speed_sources_[i] != nullptr) speed_sources_[i]->poll(t_s, speed_readings_[i]);
}

void RtLoop::cycle(double t_s, double dt_s) {
    RtCommand cmd;
    for (std::size_t k = 0; k < kCommandQueue && commands_.pop(cmd); ++k)
        apply(cmd, t_s);

    PlantReading r;
    const PlantStatus read_status = io_.read(t_s, r);
    note_plant(read_status);
    if (r.stall_s > 0.0) stall(r.stall_s);
    if (r.section_request) sup_.set_sections(r.sections);
    poll_speed(t_s, r);
    const speed::Selection sel = speed_.step(t_s, speed_readings_);
    push_state_events(t_s, r.section_request, sel);

    calibration_cycle(r);
    const std::uint32_t applied = sup_.mode() == control::Mode::off ? 0u : sup_.sections();
    control::SupervisorInput in;
    in.t_s = t_s;
    in.dt_s = dt_s;
    in.pressure_pa = r.pressure_pa;
    // A plant that cannot be read or commanded raises plant_io and is regulated no more: the
    // motor is held at 0 V. A bus that cannot be read gives no fresh pressure either.
    in.pressure_fresh = r.pressure_fresh && read_status.ok();
    in.plant_ok = read_status.ok() && !plant_failed_;
    in.speed_kmh = sel.kmh;
    in.speed_valid = sel.has_speed;
    in.speed_fallback = sel.fallback;
    in.nozzles_total = io_.nozzles_total();
    in.nozzles_for_sections = io_.nozzles_for(applied);
    const control::SupervisorOutput out = sup_.step(in);
    const PlantStatus write_status = io_.write(t_s, dt_s, out.voltage_v, out.sections);
    note_plant(write_status);
    plant_failed_ = !read_status.ok() || !write_status.ok();
    last_t_ = t_s;

    push_alarm_events(t_s);
    push_sample(t_s, r, sel, out, io_.nozzles_for(out.sections));  // what the valves do
    heartbeat_.fetch_add(1, std::memory_order_relaxed);
}

// The scenario's sections and the speed source, as the alarms: what the events last told is
// kept, and told again (as it is now) in the first period the queue has room after an
// overflow, so that the io thread's sections and source come right again. A change that was
// not told in its own period is counted as lost.
void RtLoop::push_state_events(double t_s, bool sections_changed, const speed::Selection& sel) {
    if (sections_changed || sections_untold_) {
        const bool told = events_.push(RtEvent{RtEvent::Kind::sections_by_scenario,
                                               control::Alarm::count, sup_.sections(), t_s});
        if (!told && sections_changed) events_dropped_.fetch_add(1, std::memory_order_relaxed);
        sections_untold_ = !told;
    }
    const std::uint32_t source =
        sel.active ? static_cast<std::uint8_t>(*sel.active) : RtSample::kNoSpeedSource;
    if (!source_known_) {  // the first period: where the source starts is no change
        told_source_ = source;
        source_known_ = true;
    }
    if (sel.changed || source != told_source_) {
        const bool told =
            source == told_source_ ||
            events_.push(RtEvent{RtEvent::Kind::speed_source_changed, control::Alarm::count,
                                 source, t_s});
        if (told) told_source_ = source;
        if (!told && sel.changed) events_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
}

// Every transition of an alarm is queued or counted as lost. The events carry what differs
// from what they last told (not only this period's transitions), so after an overflow the
// history is re-synchronised with the supervisor's alarms as soon as the queue has room.
void RtLoop::push_alarm_events(double t_s) {
    const std::uint32_t alarms = sup_.shown_alarms();
    const std::uint32_t changed = alarms ^ last_alarms_;  // transitions in this period
    const std::uint32_t untold = alarms ^ told_alarms_;
    last_alarms_ = alarms;
    if ((changed | untold) == 0) return;
    for (std::size_t a = 0; a < control::kAlarmCount; ++a) {
        const std::uint32_t bit = 1u << a;
        bool told = false;
        if (untold & bit) {
            told = events_.push(
                RtEvent{(alarms & bit) ? RtEvent::Kind::alarm_raised : RtEvent::Kind::alarm_cleared,
                        static_cast<control::Alarm>(a), 0, t_s});
            if (told) told_alarms_ ^= bit;
        }
        // A transition neither told nor needed any more (its alarm came back to what was
        // told, its raise having been lost) is lost all the same.
        if ((changed & bit) && !told) events_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
}

void RtLoop::push_sample(double t_s, const PlantReading& r, const speed::Selection& sel,
                         const control::SupervisorOutput& out, int nozzles_open) {
    RtSample s;
    s.cycle = cycle_;
    s.t_s = t_s;
    s.pressure_pa = r.pressure_pa;
    s.setpoint_pa = out.setpoint_pa;
    s.speed_kmh = sel.kmh;
    s.speed_valid = sel.has_speed;
    s.speed_source = sel.active ? static_cast<std::uint8_t>(*sel.active) : RtSample::kNoSpeedSource;
    s.speed_filtered_kmh = out.speed_filtered_kmh;
    s.actual_rate_lha = out.actual_rate_lha;
    s.area_ha = out.area_ha;
    s.volume_l = out.volume_l;
    s.valve_deg_est = controllers_[active_]->telemetry().valve_deg_est;
    s.valve_deg_true = io_.true_valve_deg();
    s.voltage_v = out.voltage_v;
    s.mode = sup_.mode();
    s.sections_requested = sup_.sections();
    s.sections_applied = out.sections;
    s.nozzles_open = nozzles_open;
    s.alarms = sup_.shown_alarms();
    s.latched_alarms = sup_.latched_alarms();
    s.regulating = out.regulating;
    s.setpoint_bar = sup_.pressure_setpoint_bar();
    s.rate_lha = sup_.rate_lha();
    s.controller = static_cast<std::uint8_t>(active_);
    if (!samples_.push(s)) dropped_.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace sprayd::daemon

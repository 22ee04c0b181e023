// The real-time loop: no allocation on its path, its period kept, commands applied.
#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <new>
#include <thread>

#include "control/paper_smc.hpp"
#include "control/registry.hpp"
#include "loop_rig.hpp"
#include "rt_loop.hpp"
#include "sim_plant_io.hpp"

using namespace sprayd;
using namespace sprayd::daemon;

// Every allocation of this test binary is counted while `g_counting` is set.
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocs{0};
}  // namespace

void* operator new(std::size_t n) {
    if (g_counting.load(std::memory_order_relaxed))
        g_allocs.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(n ? n : 1)) return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
    return operator new(n);
}
void operator delete(void* p) noexcept {
    std::free(p);
}
void operator delete[](void* p) noexcept {
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
    std::free(p);
}

namespace {
struct Rig {
    Rig()
        : io(scenario(), 6, 8, 2.0),
          sup(control::SafetyParams{}, control::RegulationParams{}, rate::NozzleRating{}) {
        control::ControllerSettings s;
        std::vector<std::unique_ptr<control::Controller>> cs;
        for (auto n : control::controller_names())
            cs.push_back(control::make_controller(n, s, 0.001));
        RtOptions o;
        o.realtime = false;
        rt = std::make_unique<RtLoop>(o, io, sup, std::move(cs), 0);
    }
    static sim::Scenario scenario() {
        sim::Scenario sc;
        sc.speed = {{0.0, 8.0}};
        return sc;
    }
    SimPlantIo io;
    control::Supervisor sup;
    std::unique_ptr<RtLoop> rt;
};
}  // namespace

TEST(RtLoop, NoAllocationOnTheRealTimePath) {
    Rig r;
    using K = RtCommand::Kind;
    ASSERT_TRUE(r.rt->push_command({K::set_sections, 0x3F, 0, 0, 0}));
    ASSERT_TRUE(r.rt->push_command(
        {K::set_mode, static_cast<std::uint32_t>(control::Mode::pressure), 0, 0, 0}));
    for (int k = 0; k < 200; ++k)
        r.rt->step_once();  // warm up
    // The counter sees allocations (so that this test can fail).
    g_counting = true;
    int* volatile probe = new int(1);  // volatile: the pair may not be elided
    delete probe;
    g_counting = false;
    ASSERT_EQ(g_allocs.load(), 1);
    g_allocs = 0;
    g_counting = true;
    // Every kind of command, every mode, a controller switch and section switches.
    r.rt->push_command({K::set_pressure, 0, 3.0, 0, 0});
    for (int k = 0; k < 2000; ++k)
        r.rt->step_once();
    r.rt->push_command({K::set_sections, 0x0F, 0, 0, 0});
    r.rt->push_command({K::set_controller, 1, 0, 0, 0});
    r.rt->push_command({K::set_gains, 0, 5.0, 8.0, 0.05});
    for (int k = 0; k < 2000; ++k)
        r.rt->step_once();
    r.rt->push_command({K::set_mode, static_cast<std::uint32_t>(control::Mode::rate), 0, 0, 0});
    r.rt->push_command({K::set_rate, 0, 150.0, 0, 0});
    for (int k = 0; k < 2000; ++k)
        r.rt->step_once();
    r.rt->push_command({K::set_mode, static_cast<std::uint32_t>(control::Mode::manual), 0, 0, 0});
    r.rt->push_command({K::jog, 1, 50.0, 0, 0});
    for (int k = 0; k < 500; ++k)
        r.rt->step_once();
    g_counting = false;
    EXPECT_EQ(g_allocs.load(), 0);
    // The samples went out (drained here, outside the counted window).
    std::size_t n = r.rt->drain_samples([](const RtSample&) {});
    EXPECT_GT(n, 0u);
}

TEST(RtLoop, ThreadKeepsItsPeriodWithoutAllocating) {
    Rig r;
    r.rt->start();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the thread is up
    const auto beat0 = r.rt->heartbeat();
    const auto over0 = r.rt->overruns();
    g_allocs = 0;
    g_counting = true;
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 10; ++k) {
        r.rt->push_command({RtCommand::Kind::set_pressure, 0, 2.0 + 0.1 * k, 0, 0});
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    g_counting = false;
    const auto periods = (r.rt->heartbeat() - beat0) + (r.rt->overruns() - over0);
    r.rt->stop();
    r.rt->drain_samples([](const RtSample&) {});
    EXPECT_EQ(g_allocs.load(), 0);
    // Executed plus skipped periods account for the wall time, one per millisecond.
    EXPECT_NEAR(static_cast<double>(periods), wall * 1000.0, wall * 1000.0 * 0.02 + 5);
    const auto lat = r.rt->latency().summary();
    EXPECT_GT(lat.count, 900u);
}

namespace {
// The simulated sprayer, with every command the loop writes to it kept.
struct RecordingIo final : PlantIo {
    explicit RecordingIo(SimPlantIo& p) : plant(p) {}
    std::string_view name() const override { return "recording"; }
    PlantStatus read(double t_s, PlantReading& r) override { return plant.read(t_s, r); }
    PlantStatus write(double t_s, double dt_s, double voltage_v, std::uint32_t s) override {
        voltage.store(voltage_v);
        sections.store(s);
        return plant.write(t_s, dt_s, voltage_v, s);
    }
    int nozzles_for(std::uint32_t s) const override { return plant.nozzles_for(s); }
    int nozzles_total() const override { return plant.nozzles_total(); }
    double true_valve_deg() const override { return plant.true_valve_deg(); }
    SimPlantIo& plant;
    std::atomic<double> voltage{0.0};
    std::atomic<std::uint32_t> sections{0};
};
}  // namespace

TEST(RtLoop, StopLeavesThePlantSafe) {
    SimPlantIo plant(Rig::scenario(), 6, 8, 2.0);
    RecordingIo io(plant);
    control::Supervisor sup(control::SafetyParams{}, control::RegulationParams{},
                            rate::NozzleRating{});
    std::vector<std::unique_ptr<control::Controller>> cs;
    cs.push_back(control::make_controller("sprayd", control::ControllerSettings{}, 0.001));
    RtOptions o;
    o.realtime = false;
    RtLoop rt(o, io, sup, std::move(cs), 0);
    rt.push_command({RtCommand::Kind::set_sections, 0x3F, 0, 0, 0});
    rt.push_command(
        {RtCommand::Kind::set_mode, static_cast<std::uint32_t>(control::Mode::manual), 0, 0, 0});
    rt.push_command({RtCommand::Kind::jog, 1, 1000.0, 0, 0});
    rt.start();
    // Mid-jog (the jog lasts 1 s): the motor driven at the jog voltage, the boom open.
    for (int k = 0; k < 200 && io.voltage.load() == 0.0; ++k)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ASSERT_DOUBLE_EQ(std::abs(io.voltage.load()), control::RegulationParams{}.jog_voltage_v);
    ASSERT_EQ(io.sections.load(), 0x3Fu);
    rt.stop();
    EXPECT_EQ(io.voltage.load(), 0.0);  // the motor off: the valve holds by its own friction
    EXPECT_EQ(io.sections.load(), 0u);
    EXPECT_EQ(plant.model().nozzles_open(), 0);  // sections closed
}

TEST(RtLoop, StopEndsAStallWhateverItsLength) {
    // rt_stall for a million seconds: the loop hangs (the heartbeat stops), and stop() still
    // returns at once.
    sim::Scenario sc = Rig::scenario();
    sc.faults = {{0.05, 1e6, sim::FaultKind::rt_stall}};
    test::LoopRig rig(sc);
    rig.loop->start();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    const auto beat = rig.loop->heartbeat();
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    EXPECT_EQ(rig.loop->heartbeat(), beat);  // stalled
    EXPECT_LT(beat, 200u);
    const auto t0 = std::chrono::steady_clock::now();
    rig.loop->stop();
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(200));
}

TEST(RtLoop, GainsReachTheControllersThatTakeThem) {
    // The operator's gains go to paper-smc, never to paper-smc-tuned (its own fixed gains).
    Rig r;
    r.rt->push_command({RtCommand::Kind::set_gains, 0, 3.0, 8.0, 0.05});
    r.rt->step_once();
    const control::ControllerSettings defaults;
    for (const auto& c : r.rt->controllers()) {
        const auto* p = dynamic_cast<const control::PaperSmc*>(c.get());
        if (p == nullptr) continue;
        if (c->name() == "paper-smc") {
            EXPECT_DOUBLE_EQ(p->params().E, 3.0);
            EXPECT_DOUBLE_EQ(p->params().a, 8.0);
            EXPECT_DOUBLE_EQ(p->params().hhat_s, 0.05);
        } else {
            EXPECT_DOUBLE_EQ(p->params().E, defaults.paper_smc_tuned.E) << c->name();
        }
    }
}

TEST(LatencyHistogram, Percentiles) {
    LatencyHistogram h;
    for (int i = 0; i < 1000; ++i)
        h.record(i < 990 ? 50 : 5000);
    const auto s = h.summary();
    EXPECT_EQ(s.count, 1000u);
    EXPECT_DOUBLE_EQ(s.p50, 50.0);
    EXPECT_DOUBLE_EQ(s.p99, 50.0);
    EXPECT_NEAR(s.p999, 5000.0, 100.0);
    EXPECT_DOUBLE_EQ(s.max, 5000.0);
}

TEST(RtLoop, SpeedFallsBackToTheTypedSpeedAndRecovers) {
    // The scenario's speed (8 km/h) stops for 1 s; the typed speed (5 km/h) stands in, with an
    // alarm and an event each way.
    sim::Scenario sc;
    sc.speed = {{0.0, 8.0}};
    sc.faults = {{1.0, 1.0, sim::FaultKind::speed_lost}};
    test::LoopRig rig(sc);
    RtLoop& rt = *rig.loop;
    const control::Supervisor& sup = rig.sup;
    rt.push_command({RtCommand::Kind::set_speed, 0, 5.0, 0, 0});
    std::vector<RtEvent> events;
    auto run = [&](int ms) {
        for (int k = 0; k < ms; ++k)
            rt.step_once();
        rt.drain_events([&](const RtEvent& e) { events.push_back(e); });
    };
    RtSample last;
    run(900);
    rt.drain_samples([&](const RtSample& x) { last = x; });
    EXPECT_EQ(last.speed_source, static_cast<std::uint8_t>(speed::Source::sim));
    EXPECT_DOUBLE_EQ(last.speed_kmh, 8.0);
    EXPECT_FALSE(sup.alarm(control::Alarm::speed_fallback));
    run(700);  // t = 1.6 s: the sim speed has been gone for 0.6 s (stale after 0.5 s)
    rt.drain_samples([&](const RtSample& x) { last = x; });
    EXPECT_EQ(last.speed_source, static_cast<std::uint8_t>(speed::Source::fixed));
    EXPECT_DOUBLE_EQ(last.speed_kmh, 5.0);
    EXPECT_TRUE(sup.alarm(control::Alarm::speed_fallback));
    run(1000);  // t = 2.6 s: back
    rt.drain_samples([&](const RtSample& x) { last = x; });
    EXPECT_EQ(last.speed_source, static_cast<std::uint8_t>(speed::Source::sim));
    EXPECT_FALSE(sup.alarm(control::Alarm::speed_fallback));
    int changes = 0, raised = 0, cleared = 0;
    for (const auto& e : events) {
        if (e.kind == RtEvent::Kind::speed_source_changed) ++changes;
        if (e.alarm == control::Alarm::speed_fallback && e.kind == RtEvent::Kind::alarm_raised)
            ++raised;
        if (e.alarm == control::Alarm::speed_fallback && e.kind == RtEvent::Kind::alarm_cleared)
            ++cleared;
    }
    EXPECT_EQ(changes, 2);
    EXPECT_EQ(raised, 1);
    EXPECT_EQ(cleared, 1);
}

TEST(RtLoop, AnEventQueueOverflowIsCountedAndTheAlarmsToldAgain) {
    // The fallback of SpeedFallsBackToTheTypedSpeedAndRecovers with room for one event and an
    // io thread that does not drain until 1.6 s: the speed-source change fills the queue, the
    // speed_fallback raise finds it full. Each lost event is counted and the alarm told in the
    // first period with room, so the history sees it raised and then cleared, never a lone
    // "cleared".
    sim::Scenario sc;
    sc.speed = {{0.0, 8.0}};
    sc.faults = {{1.0, 1.0, sim::FaultKind::speed_lost}};
    test::LoopRig rig(sc, RtLoop::sim_speed(), nullptr, 1);
    RtLoop& rt = *rig.loop;
    rt.push_command({RtCommand::Kind::set_speed, 0, 5.0, 0, 0});
    std::vector<RtEvent> events;
    auto drain = [&] { rt.drain_events([&](const RtEvent& e) { events.push_back(e); }); };
    for (int k = 0; k < 1600; ++k)
        rt.step_once();
    ASSERT_TRUE(rig.sup.alarm(control::Alarm::speed_fallback));
    drain();
    EXPECT_EQ(rt.events_dropped(), 1u);
    ASSERT_EQ(events.size(), 1u);
    EXPECT_EQ(events[0].kind, RtEvent::Kind::speed_source_changed);
    for (int k = 0; k < 1000; ++k) {  // to 2.6 s, drained every period
        rt.step_once();
        drain();
    }
    // At 2 s the speed comes back: the change of source and the clear come in the same period
    // and the clear finds the one place taken; it is told in the next period.
    EXPECT_FALSE(rig.sup.alarm(control::Alarm::speed_fallback));
    EXPECT_EQ(rt.events_dropped(), 2u);
    std::vector<RtEvent::Kind> fallback;
    for (const auto& e : events)
        if (e.alarm == control::Alarm::speed_fallback) fallback.push_back(e.kind);
    EXPECT_EQ(fallback, (std::vector<RtEvent::Kind>{RtEvent::Kind::alarm_raised,
                                                     RtEvent::Kind::alarm_cleared}));
}

TEST(RtLoop, AfterAnOverflowTheSpeedSourceIsToldAsItIsNow) {
    // Room for one event and no draining from 0.2 s to 2.5 s: the change to the typed speed
    // (1.5 s) takes the place, the change back to the simulated one (2 s) finds the queue
    // full. In the first period with room the io thread must hear the source as it is now.
    sim::Scenario sc;
    sc.speed = {{0.0, 8.0}};
    sc.faults = {{1.0, 1.0, sim::FaultKind::speed_lost}};
    test::LoopRig rig(sc, RtLoop::sim_speed(), nullptr, 1);
    RtLoop& rt = *rig.loop;
    rt.push_command({RtCommand::Kind::set_speed, 0, 5.0, 0, 0});
    std::vector<RtEvent> events;
    auto drain = [&] { rt.drain_events([&](const RtEvent& e) { events.push_back(e); }); };
    for (int k = 0; k < 200; ++k) {
        rt.step_once();
        drain();
    }
    // Where the source starts (the scenario's speed) is no change: no event.
    const auto sim_source = static_cast<std::uint32_t>(speed::Source::sim);
    std::uint32_t told = sim_source;
    auto last_source = [&] {
        for (const auto& e : events)
            if (e.kind == RtEvent::Kind::speed_source_changed) told = e.value;
        events.clear();
        return told;
    };
    ASSERT_EQ(last_source(), sim_source);
    for (int k = 0; k < 2300; ++k)
        rt.step_once();
    drain();
    EXPECT_EQ(last_source(), static_cast<std::uint32_t>(speed::Source::fixed));
    EXPECT_GE(rt.events_dropped(), 2u);  // the change back and the fallback alarm's raise
    rt.step_once();
    drain();
    EXPECT_EQ(last_source(), sim_source) << "the source was left as the io thread last heard it";
}

// A section switched through the command queue reaches the plant and the controller in the same
// period, so that a controller can react before the pressure does.
namespace {
struct NozzleSpy final : control::Controller {
    std::string_view name() const override { return "spy"; }
    void reset(double) override {}
    double update(const control::ControlInput& in) override {
        told = in.nozzles_open;
        return 0.0;
    }
    control::ControllerTelemetry telemetry() const override { return {}; }
    int told = -1;
};
}  // namespace

TEST(RtLoop, SectionsReachThePlantAndTheControllerInTheSamePeriod) {
    sim::Scenario sc;
    sc.speed = {{0.0, 8.0}};
    auto owned = std::make_unique<NozzleSpy>();
    auto* spy = owned.get();
    test::LoopRig rig(sc, RtLoop::sim_speed(), std::move(owned));
    RtLoop& rt = *rig.loop;
    const SimPlantIo& io = rig.io;
    using K = RtCommand::Kind;
    rt.push_command({K::set_sections, 0x3F, 0, 0, 0});
    rt.push_command({K::set_pressure, 0, 3.0, 0, 0});
    rt.push_command({K::set_mode, static_cast<std::uint32_t>(control::Mode::pressure), 0, 0, 0});
    for (int k = 0; k < 200; ++k)
        rt.step_once();
    ASSERT_EQ(spy->told, 48);
    EXPECT_EQ(io.model().nozzles_open(), 48);
    for (std::uint32_t mask : {0x3Eu, 0x30u, 0x3Fu, 0x01u}) {
        rt.push_command({K::set_sections, mask, 0, 0, 0});
        rt.step_once();  // one period
        const int want = 8 * std::popcount(mask);
        EXPECT_EQ(spy->told, want) << std::hex << mask;
        EXPECT_EQ(io.model().nozzles_open(), want) << std::hex << mask;
    }
}

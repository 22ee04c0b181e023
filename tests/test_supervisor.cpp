// Modes and the always-on safety functions, without threads or I/O.
#include <gtest/gtest.h>

#include <cmath>

#include "control/supervisor.hpp"

using namespace sprayd::control;

namespace {
// A controller that records what it was asked and returns a fixed voltage.
struct FakeController final : Controller {
    std::string_view name() const override { return "fake"; }
    void reset(double p) override {
        ++resets;
        last_reset_pa = p;
    }
    double update(const ControlInput& in) override {
        last = in;
        ++updates;
        return 5.0;
    }
    ControllerTelemetry telemetry() const override { return {}; }
    void follow(double v, const ControlInput& in) override {
        ++follows;
        followed_v = v;
        last_followed = in;
    }
    int resets = 0, updates = 0, follows = 0;
    double followed_v = 0;
    ControlInput last_followed;
    double last_reset_pa = 0;
    ControlInput last;
};

struct Rig {
    Rig() : sup(SafetyParams{}, RegulationParams{}, sprayd::rate::NozzleRating{}) {
        sup.set_controller(&ctl);
    }
    SupervisorOutput step(double bar, bool fresh = true, double kmh = 0, bool speed = false,
                          bool plant_ok = true) {
        SupervisorInput in;
        in.plant_ok = plant_ok;
        in.t_s = t;
        in.pressure_pa = bar * 1e5;
        in.pressure_fresh = fresh;
        in.speed_kmh = kmh;
        in.speed_valid = speed;
        in.nozzles_total = 48;
        in.nozzles_for_sections = 48;
        t += 0.001;
        return sup.step(in);
    }
    FakeController ctl;
    Supervisor sup;
    double t = 0;
};
}  // namespace

TEST(Supervisor, StartsOffWithSectionsClosedAndTheValveHolding) {
    Rig r;
    r.sup.set_sections(0x3F);
    const auto out = r.step(2.0);
    EXPECT_EQ(r.sup.mode(), Mode::off);
    EXPECT_EQ(out.sections, 0u);
    EXPECT_EQ(out.voltage_v, 0.0);
    EXPECT_FALSE(out.regulating);
    EXPECT_EQ(r.ctl.updates, 0);
}

TEST(Supervisor, PressureModeRunsTheControllerFromABumplessStart) {
    Rig r;
    r.sup.set_sections(0x3F);
    r.sup.set_pressure_setpoint(3.0);
    r.sup.set_mode(Mode::pressure);
    const auto out = r.step(2.0);
    EXPECT_TRUE(out.regulating);
    EXPECT_EQ(out.sections, 0x3Fu);
    EXPECT_EQ(out.voltage_v, 5.0);
    EXPECT_EQ(r.ctl.resets, 1);
    EXPECT_DOUBLE_EQ(r.ctl.last_reset_pa, 2.0e5);
    EXPECT_DOUBLE_EQ(r.ctl.last.setpoint_pa, 3.0e5);
    r.step(2.0);
    EXPECT_EQ(r.ctl.resets, 1);  // only on the way in
}

TEST(Supervisor, RateModeFollowsTheFormulaAndClampsWithAlarms) {
    Rig r;
    r.sup.set_sections(0x3F);
    r.sup.set_rate(200.0);
    r.sup.set_mode(Mode::rate);
    auto hold = [&](double kmh, double seconds) {
        SupervisorOutput out;
        // (a live reading: one that never changes while the valve is driven is "stuck")
        for (int k = 0; k < static_cast<int>(seconds * 1000); ++k)
            out = r.step(2.0 + 1e-6 * (k % 7), true, kmh, true);
        return out;
    };
    // 200 L/ha at 8 km/h with 0.5 m spacing and 1.58 L/min at 3 bar: 2.136 bar.
    auto out = hold(8.0, 8.0);  // 16 time constants of the speed filter
    EXPECT_NEAR(out.setpoint_pa / 1e5, 3.0 * std::pow(200.0 * 8 * 0.5 / 600 / 1.58, 2), 1e-4);
    EXPECT_NEAR(out.setpoint_pa / 1e5, 2.136, 1e-3);
    EXPECT_TRUE(out.regulating);
    out = hold(20.0, 4.0);  // 13.3 bar needed
    EXPECT_TRUE(r.sup.alarm(Alarm::too_fast));
    EXPECT_DOUBLE_EQ(out.setpoint_pa / 1e5, 5.0);
    out = hold(4.0, 4.0);  // 0.53 bar
    EXPECT_FALSE(r.sup.alarm(Alarm::too_fast));
    EXPECT_TRUE(r.sup.alarm(Alarm::too_slow));
    out = hold(0.8, 4.0);  // below "regulation off below": the valve holds, the boom stays open
    EXPECT_FALSE(out.regulating);
    EXPECT_EQ(out.voltage_v, 0.0);
    EXPECT_EQ(out.sections, 0x3Fu);
    out = hold(0.2, 4.0);  // below "sprayer off below": the boom closes
    EXPECT_EQ(out.sections, 0u);
}

TEST(Supervisor, RateSetPointIsFilteredAndRateLimited) {
    Rig r;
    r.sup.set_sections(0x3F);
    r.sup.set_mode(Mode::rate);
    SupervisorOutput out;
    for (int k = 0; k < 4000; ++k)
        out = r.step(2.0 + 1e-6 * (k % 7), true, 6.0, true);
    const double before = out.setpoint_pa / 1e5;  // 1.20 bar
    // The speed reading jumps to 12 km/h (4.8 bar): the set-point moves no faster than
    // 2 bar/s, and the filtered speed gets there in a few time constants.
    double fastest = 0.0, last = before;
    for (int k = 0; k < 8000; ++k) {
        out = r.step(2.0 + 1e-6 * (k % 7), true, 12.0, true);
        fastest = std::max(fastest, (out.setpoint_pa / 1e5 - last) / 0.001);
        last = out.setpoint_pa / 1e5;
    }
    EXPECT_LE(fastest, 2.0 + 1e-9);
    EXPECT_NEAR(last, 3.0 * std::pow(200.0 * 12 * 0.5 / 600 / 1.58, 2), 1e-3);
    EXPECT_NEAR(out.speed_filtered_kmh, 12.0, 0.01);
}

TEST(Supervisor, AreaVolumeAndActualRate) {
    Rig r;  // 48 nozzles open, 0.5 m apart: a 24 m boom
    r.sup.set_sections(0x3F);
    r.sup.set_mode(Mode::pressure);
    SupervisorOutput out;
    for (int k = 0; k < 60000; ++k)
        out = r.step(3.0 + 1e-12 * (k % 7), true, 8.0, true);  // one minute at 3 bar
    // 8 km/h x 24 m for 60 s = 3200 m^2 = 0.32 ha; 48 x 1.58 L/min for a minute = 75.84 L.
    EXPECT_NEAR(out.area_ha, 0.32, 1e-6);
    EXPECT_NEAR(out.volume_l, 75.84, 1e-6);
    // 1.58 L/min per nozzle at 8 km/h and 0.5 m: 237 L/ha.
    EXPECT_NEAR(out.actual_rate_lha, 1.58 * 600 / (8 * 0.5), 1e-6);
}

TEST(Supervisor, OverpressureDrivesTheValveOpenInAnyMode) {
    for (Mode m : {Mode::off, Mode::manual, Mode::pressure}) {
        Rig r;
        r.sup.set_mode(m);
        SupervisorOutput out;
        for (int k = 0; k < 10; ++k)
            out = r.step(6.8);
        EXPECT_TRUE(r.sup.alarm(Alarm::overpressure));
        EXPECT_EQ(out.voltage_v, -12.0) << mode_name(m);  // negative: opening
        for (int k = 0; k < 50; ++k)
            out = r.step(6.2);  // below the limit, above the clear level
        EXPECT_TRUE(r.sup.alarm(Alarm::overpressure));
        for (int k = 0; k < 150; ++k)
            out = r.step(5.5);
        EXPECT_FALSE(r.sup.alarm(Alarm::overpressure));
    }
}

TEST(Supervisor, LostSignalStopsRegulationWithin50ms) {
    Rig r;
    r.sup.set_mode(Mode::pressure);
    for (int k = 0; k < 100; ++k)
        r.step(2.0);
    int ms = 0;
    SupervisorOutput out;
    while (!r.sup.alarm(Alarm::pressure_lost) && ms < 1000) {
        out = r.step(2.0, false);
        ++ms;
    }
    EXPECT_LE(ms, 50);
    EXPECT_EQ(out.voltage_v, 0.0);
    EXPECT_FALSE(out.regulating);
    for (int k = 0; k < 5; ++k)
        out = r.step(2.0);
    EXPECT_FALSE(r.sup.alarm(Alarm::pressure_lost));
    EXPECT_TRUE(out.regulating);
    EXPECT_EQ(r.ctl.resets, 2);  // restarted bumplessly after the fault
}

TEST(Supervisor, OutOfRangeSignalRaisesWithin50ms) {
    for (double bad : {-1.25, 15.0}) {
        Rig r;
        r.sup.set_mode(Mode::pressure);
        for (int k = 0; k < 100; ++k)
            r.step(2.0);
        int ms = 0;
        SupervisorOutput out;
        while (!r.sup.alarm(Alarm::pressure_out_of_range) && ms < 1000) {
            out = r.step(bad);
            ++ms;
        }
        EXPECT_LE(ms, 50) << bad;
        EXPECT_EQ(out.voltage_v, 0.0);
        EXPECT_FALSE(r.sup.alarm(Alarm::overpressure)) << "a short is not an overpressure";
        for (int k = 0; k < 20; ++k)
            out = r.step(2.0 + k * 1e-4);
        EXPECT_FALSE(r.sup.alarm(Alarm::pressure_out_of_range));
    }
}

TEST(Supervisor, StuckSignalWhileDrivenRaises) {
    Rig r;  // the fake controller always drives at 5 V
    r.sup.set_mode(Mode::pressure);
    int ms = 0;
    while (!r.sup.alarm(Alarm::pressure_stuck) && ms < 3000) {
        r.step(2.5);  // exactly the same reading every period
        ++ms;
    }
    EXPECT_GE(ms, 1000);
    EXPECT_LE(ms, 1000 + 50);
}

TEST(Supervisor, JogOnlyInManualAndOnlyForItsTime) {
    Rig r;
    r.sup.jog(1, 100, r.t);
    EXPECT_EQ(r.step(2.0).voltage_v, 0.0);  // off: ignored
    r.sup.set_mode(Mode::manual);
    r.sup.jog(-1, 20, r.t);
    int on = 0;
    for (int k = 0; k < 100; ++k)
        if (r.step(2.0).voltage_v == -12.0) ++on;
    EXPECT_EQ(on, 20);
}

// A jog closed that takes the boom past the limit ends there: once the opening drive has
// brought the pressure back, the rest of the jog does not close the valve into it again.
TEST(Supervisor, AJogIntoOverpressureEndsThere) {
    Rig r;
    r.sup.set_mode(Mode::manual);
    r.sup.jog(+1, 5000, r.t);
    EXPECT_EQ(r.step(5.0).voltage_v, RegulationParams{}.jog_voltage_v);
    for (int k = 0; k < 10; ++k)
        r.step(6.8);
    EXPECT_TRUE(r.sup.alarm(Alarm::overpressure));
    for (int k = 0; k < 150; ++k)
        r.step(5.5);
    ASSERT_FALSE(r.sup.alarm(Alarm::overpressure));
    EXPECT_EQ(r.step(5.5).voltage_v, 0.0) << "the jog went on closing the valve";
    r.sup.jog(+1, 100, r.t);  // the operator jogs again: it is a new jog
    EXPECT_EQ(r.step(5.5).voltage_v, RegulationParams{}.jog_voltage_v);
}

TEST(Supervisor, NoRateAlarmsWithTheBoomClosed) {
    Rig r;
    r.sup.set_mode(Mode::rate);
    SupervisorInput in;
    in.pressure_pa = 3e5;
    in.speed_kmh = 3.0;  // too slow for 200 L/ha ...
    in.speed_valid = true;
    in.nozzles_total = 48;
    in.nozzles_for_sections = 0;  // ... but nothing is being sprayed
    const auto out = r.sup.step(in);
    EXPECT_FALSE(r.sup.alarm(Alarm::too_slow));
    EXPECT_FALSE(out.regulating);
}

TEST(Supervisor, OutOfRangeWithReadingsOnlyEveryFewPeriods) {
    // A CAN transducer sends every 10 or 20 ms; between its frames the loop holds the last
    // value. A broken or shorted wire must still raise its alarm within 50 ms, and a short
    // must never be taken for an overpressure.
    for (int every : {2, 10, 20}) {
        for (double bad : {-1.25, 15.0}) {
            Rig r;
            r.sup.set_mode(Mode::pressure);
            for (int k = 0; k < 100; ++k)
                r.step(2.0, k % every == 0);
            int ms = 0;
            SupervisorOutput out;
            bool regulated_on_bad = false;
            while (!r.sup.alarm(Alarm::pressure_out_of_range) && ms < 1000) {
                out = r.step(bad, ms % every == 0);
                if (ms >= every && out.regulating) regulated_on_bad = true;
                ++ms;
            }
            EXPECT_LE(ms, 50) << "every " << every << " ms, " << bad << " bar";
            EXPECT_FALSE(regulated_on_bad) << "every " << every << " ms, " << bad << " bar";
            for (int k = 0; k < 60; ++k) {
                out = r.step(bad, k % every == 0);
                EXPECT_EQ(out.voltage_v, 0.0);
            }
            EXPECT_FALSE(r.sup.alarm(Alarm::overpressure)) << "every " << every;
        }
    }
}

TEST(Supervisor, OffTargetWhenThePressureStaysFarFromTheSetPoint) {
    Rig r;  // readings that wobble, as a real transducer's do (a frozen one would be "stuck")
    r.sup.set_sections(0x3F);
    r.sup.set_pressure_setpoint(3.0);
    r.sup.set_mode(Mode::pressure);
    // 2.8 bar is 6.7 % off: inside the 10 % band, never an alarm.
    for (int k = 0; k < 8000; ++k)
        r.step(2.8 + 1e-4 * (k % 2));
    EXPECT_FALSE(r.sup.alarm(Alarm::off_target));
    // 2.0 bar is 33 % off: the alarm after 5 s, not before.
    for (int k = 0; k < 4900; ++k)
        r.step(2.0 + 1e-4 * (k % 2));
    EXPECT_FALSE(r.sup.alarm(Alarm::off_target));
    for (int k = 0; k < 300; ++k)
        r.step(2.0 + 1e-4 * (k % 2));
    EXPECT_TRUE(r.sup.alarm(Alarm::off_target));
    EXPECT_EQ(alarm_code(Alarm::off_target), "off_target");
    // Back to 2.8 bar: still more than half the band off, so it stays ...
    for (int k = 0; k < 1000; ++k)
        r.step(2.8 + 1e-4 * (k % 2));
    EXPECT_TRUE(r.sup.alarm(Alarm::off_target));
    // ... and clears within 5 % of the set-point.
    for (int k = 0; k < 1000; ++k)
        r.step(2.95 + 1e-4 * (k % 2));
    EXPECT_FALSE(r.sup.alarm(Alarm::off_target));
    // Not regulating (off): no alarm, however far.
    r.sup.set_mode(Mode::off);
    for (int k = 0; k < 8000; ++k)
        r.step(1.0 + 1e-4 * (k % 2));
    EXPECT_FALSE(r.sup.alarm(Alarm::off_target));
}

TEST(Supervisor, APlantThatCannotBeCommandedRaisesPlantIoAndHoldsTheValve) {
    Rig r;
    r.sup.set_mode(Mode::pressure);
    for (int k = 0; k < 100; ++k)
        ASSERT_TRUE(r.step(2.0).regulating);
    // The motor command could not be sent: the transducer still reads, nothing else is wrong.
    const auto out = r.step(2.0, true, 0, false, false);
    EXPECT_TRUE(r.sup.alarm(Alarm::plant_io));
    EXPECT_FALSE(r.sup.alarm(Alarm::pressure_lost));
    EXPECT_EQ(alarm_code(Alarm::plant_io), "plant_io");
    EXPECT_NE(alarm_message(Alarm::plant_io).find("regulation stopped"), std::string_view::npos);
    EXPECT_FALSE(out.regulating);
    EXPECT_EQ(out.voltage_v, 0.0);
    // Overpressure still drives open: the command may get through.
    for (int k = 0; k < 10; ++k)
        r.step(6.8, true, 0, false, false);
    EXPECT_LT(r.step(6.8, true, 0, false, false).voltage_v, 0.0);
    for (int k = 0; k < 200; ++k)
        r.step(2.0);
    EXPECT_FALSE(r.sup.alarm(Alarm::plant_io));
    EXPECT_TRUE(r.step(2.0).regulating);
}

TEST(Supervisor, SafetyAlarmsLatchUntilAcknowledgedTheirActionDoesNot) {
    Rig r;
    r.sup.set_mode(Mode::manual);
    for (int k = 0; k < 20; ++k)
        r.step(6.8);
    ASSERT_TRUE(r.sup.alarm(Alarm::overpressure));
    const auto bit = 1u << static_cast<unsigned>(Alarm::overpressure);
    // The pressure comes down: the drive open stops, the alarm stays shown.
    SupervisorOutput out;
    for (int k = 0; k < 300; ++k)
        out = r.step(3.0);
    EXPECT_FALSE(r.sup.alarm(Alarm::overpressure));
    EXPECT_EQ(out.voltage_v, 0.0);
    EXPECT_NE(r.sup.shown_alarms() & bit, 0u);
    EXPECT_NE(r.sup.latched_alarms() & bit, 0u);
    r.sup.acknowledge();
    EXPECT_EQ(r.sup.shown_alarms() & bit, 0u);
    // An alarm still active when acknowledged stays, and latches again.
    for (int k = 0; k < 20; ++k)
        r.step(6.8);
    r.sup.acknowledge();
    EXPECT_NE(r.sup.shown_alarms() & bit, 0u);
    for (int k = 0; k < 300; ++k)
        r.step(3.0);
    EXPECT_NE(r.sup.latched_alarms() & bit, 0u);
    // Alarms that are not about safety come and go with their condition.
    EXPECT_FALSE(is_safety_alarm(Alarm::too_fast));
    EXPECT_FALSE(is_safety_alarm(Alarm::speed_fallback));
    EXPECT_TRUE(is_safety_alarm(Alarm::plant_io));
}

// Every period the controller is not in charge it is told the voltage the valve was given:
// the operator's jog, the opening on overpressure, 0 V while the valve holds; with the boom
// closed it is told no nozzle is open.
TEST(Supervisor, TellsTheControllerTheVoltageItDidNotApply) {
    Rig r;
    r.sup.set_sections(0x3F);
    r.step(2.0);
    EXPECT_EQ(r.ctl.follows, 1);
    EXPECT_EQ(r.ctl.followed_v, 0.0);
    EXPECT_EQ(r.ctl.last_followed.nozzles_open, 0);  // off: the boom is closed
    r.sup.set_mode(Mode::manual);
    r.sup.jog(+1, 100.0, r.t);
    r.step(2.0);
    EXPECT_EQ(r.ctl.followed_v, RegulationParams{}.jog_voltage_v);
    EXPECT_EQ(r.ctl.last_followed.nozzles_open, 48);
    EXPECT_NEAR(r.ctl.last_followed.t_s, r.t - 0.001, 1e-9);
    r.sup.set_mode(Mode::pressure);
    const int before = r.ctl.follows;
    r.step(2.0);
    EXPECT_EQ(r.ctl.follows, before);  // in charge: update(), not follow()
    EXPECT_EQ(r.ctl.updates, 1);
    EXPECT_NEAR(r.ctl.last.t_s, r.t - 0.001, 1e-9);
    for (int i = 0; i < 10; ++i)
        r.step(7.0);
    EXPECT_TRUE(r.sup.alarm(Alarm::overpressure));
    EXPECT_GT(r.ctl.follows, before);
    EXPECT_EQ(r.ctl.followed_v, -SafetyParams{}.open_voltage_v);
}

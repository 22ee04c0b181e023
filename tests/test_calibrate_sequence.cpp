// The commissioning sequence on the simulated sprayer (the evaluation model, through the same
// supervisor as the daemon): what it measures against the plant's own constants, the limits it
// keeps, and how it stops.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <utility>

#include "calibrate/fit.hpp"
#include "calibrate/ripple_mean.hpp"
#include "calibrate/sim_run.hpp"
#include "model/evaluation_model.hpp"
#include "sim/control_benchmark.hpp"

using namespace sprayd;
using calibrate::Estimate;

namespace {

void expect_pct(const Estimate& e, const Estimate& truth, double pct, const char* what) {
    ASSERT_TRUE(e.ok()) << what << ": " << e.refused;
    EXPECT_NEAR(e.value, truth.value, std::abs(truth.value) * pct / 100.0) << what;
    EXPECT_GT(e.sd, 0.0) << what;
}

void expect_all(const calibrate::Result& r, const calibrate::Result& t) {
    expect_pct(r.km_close, t.km_close, 5, "km_close");
    expect_pct(r.km_open, t.km_open, 5, "km_open");
    expect_pct(r.c0_close, t.c0_close, 5, "c0_close");
    expect_pct(r.c0_open, t.c0_open, 5, "c0_open");
    expect_pct(r.c1_close, t.c1_close, 7, "c1_close");
    expect_pct(r.c1_open, t.c1_open, 7, "c1_open");
    expect_pct(r.alpha, t.alpha, 5, "alpha");
    expect_pct(r.beta, t.beta, 5, "beta");
    expect_pct(r.gamma, t.gamma, 5, "gamma");
    expect_pct(r.ripple_hz, t.ripple_hz, 1, "ripple_hz");
    expect_pct(r.lag_s, t.lag_s, 5, "lag_s");  // the accumulator's own, 2 p C(p) / K_p
    ASSERT_TRUE(r.delay_close_s.ok()) << r.delay_close_s.refused;
    ASSERT_TRUE(r.delay_open_s.ok()) << r.delay_open_s.refused;
    EXPECT_NEAR(r.delay_close_s.value, t.delay_close_s.value, 0.010);
    EXPECT_NEAR(r.delay_open_s.value, t.delay_open_s.value, 0.010);
    EXPECT_TRUE(r.angle_reference);
}

}  // namespace

TEST(CalibrateSequence, MeasuresTheTableIIPlant) {
    const model::PlantParams plant;
    const calibrate::CalibrateParams p;
    const auto run = calibrate::run_on_sim(plant, p, model::ReducedParams{});
    ASSERT_EQ(run.state, calibrate::RunState::done) << calibrate::abort_text(run.reason) << " in "
                                                  << calibrate::phase_name(run.phase);
    expect_all(run.result, calibrate::truth_of(plant, run.result.lag_at_bar));
    EXPECT_LT(run.result.duration_s, p.max_s);
    // The holds stay in the limits; only the angle reference takes the pressure away.
    EXPECT_LT(run.max_bar, p.max_bar + p.margin_bar);
    // Theorem 2 for the larger delay and its uncertainty: E < pi / (2 h), below the bound of the
    // true 0.23 s (6.83), and not by more than the 10 ms the delay may miss by (6.54).
    EXPECT_LT(run.result.e_max, 6.83);
    EXPECT_GT(run.result.e_max, 6.54);
    EXPECT_NEAR(run.result.suggested.hhat_s, 0.23, 0.01);
}

// The error an estimate makes, in its own sds: two or three of them are a fair margin.
static void expect_honest(const Estimate& e, const Estimate& truth, const char* what) {
    ASSERT_TRUE(e.ok()) << what << ": " << e.refused;
    EXPECT_LE(std::abs(e.value - truth.value), 3.0 * e.sd)
        << what << " = " << e.value << " +- " << e.sd << ", truth " << truth.value;
}

// K_m, c0 and c1 each way, each within three of its own sds.
static void expect_valve_honest(const calibrate::Result& r, const calibrate::Result& t) {
    expect_honest(r.km_close, t.km_close, "km_close");
    expect_honest(r.km_open, t.km_open, "km_open");
    expect_honest(r.c0_close, t.c0_close, "c0_close");
    expect_honest(r.c0_open, t.c0_open, "c0_open");
    expect_honest(r.c1_close, t.c1_close, "c1_close");
    expect_honest(r.c1_open, t.c1_open, "c1_open");
}

// The population's plant `index` of `seed`, the sequence run on it to its end.
struct PopulationRun {
    model::PlantParams plant;
    calibrate::SimRun run;
};
static PopulationRun run_population_plant(std::int64_t seed, int index) {
    const auto plants = sim::population_plants(index + 1, seed);
    PopulationRun out{sim::population_params(plants[static_cast<std::size_t>(index)],
                                             model::PlantParams{}),
                      {}};
    out.run = calibrate::run_on_sim(out.plant, {}, model::ReducedParams{});
    return out;
}

// The run came to its end and every estimate is within its goal; `t` is the plant's own.
static void expect_done_within_goals(const PopulationRun& pr, calibrate::Result& t) {
    ASSERT_EQ(pr.run.state, calibrate::RunState::done) << calibrate::abort_text(pr.run.reason);
    t = calibrate::truth_of(pr.plant, pr.run.result.lag_at_bar);
    expect_all(pr.run.result, t);
}

TEST(CalibrateSequence, AFastStickyValveIsMeasuredWithHonestSds) {
    // The population's plant 17 of seed 1: K_m x1.38, the dead zone x1.16, a breakaway twice the
    // running friction. Its short pulses lose travel to the motor's lags: counted as K_m (u - c0)
    // T alone, K_m and c0 came out 5 % high with sds of a tenth of that.
    const PopulationRun pr = run_population_plant(1, 17);
    calibrate::Result t;
    expect_done_within_goals(pr, t);
    if (HasFatalFailure()) return;
    const auto& run = pr.run;
    const auto& r = run.result;
    expect_valve_honest(r, t);
    expect_honest(r.delay_close_s, t.delay_close_s, "delay_close_s");
    expect_honest(r.delay_open_s, t.delay_open_s, "delay_open_s");
    expect_honest(r.alpha, t.alpha, "alpha");
}

TEST(CalibrateSequence, AStickyValvesBreakawayIsFittedWithItsRunningFriction) {
    // Seed 3 plant 6: a breakaway 1.95 times the running friction (c1 9.6 V, c0 4.9 V), so the
    // pulses can only run between 9.6 and 12 V. The bisection's top probe, 0.2 mV above c1, waits
    // 5.4 ms for its current where the bracket's middle said 2.2 ms: its travel 4 % too long,
    // carried into c0 and K_m (+7 % and +6 %, at 3-4 sd). c1 is now fitted with them.
    const PopulationRun pr = run_population_plant(3, 6);
    calibrate::Result t;
    expect_done_within_goals(pr, t);
    if (HasFatalFailure()) return;
    const auto& run = pr.run;
    expect_valve_honest(run.result, t);
}

TEST(CalibrateSequence, LongPulsesAcrossTheMapsBendReadTheDelay) {
    // Seed 3 plant 12: the largest nozzles drawn (x1.49), so the opening pulses that move the
    // pressure by the step run 0.2-0.37 s, across the bend of (20). Fitted as a ramp straight in
    // sqrt(bar), their delay read 25 ms long (0.284 s against 0.258 s; the opening pulses after a
    // closing one, short, read 0.261 s). The ramp is now straight in the angle, through the map.
    const PopulationRun pr = run_population_plant(3, 12);
    calibrate::Result t;
    expect_done_within_goals(pr, t);
    if (HasFatalFailure()) return;
    const auto& run = pr.run;
    expect_honest(run.result.delay_open_s, t.delay_open_s, "delay_open_s");
    expect_honest(run.result.delay_close_s, t.delay_close_s, "delay_close_s");
    EXPECT_NEAR(run.result.delay_open_s.value, t.delay_open_s.value, 0.005);
}

TEST(CalibrateSequence, OnANoisyRecordTheHoseDoesNotTradeAgainstTheDelay) {
    // Seed 9 plant 4: the sensor's noise x4.79, near the draw's top. Each pulse fitted with its
    // own hose section read it at 6-13 Hz with damping 0.20-0.58 (near 9 Hz and 0.5 on a quiet
    // record), and a fast, light hose late: the closing pulses' delays 4.4-15 ms long, their
    // mean 11.7 ms (3.9 sd). The pulses are now fitted again with the circuit's hose.
    const PopulationRun pr = run_population_plant(9, 4);
    calibrate::Result t;
    expect_done_within_goals(pr, t);
    if (HasFatalFailure()) return;
    const auto& run = pr.run;
    expect_honest(run.result.delay_close_s, t.delay_close_s, "delay_close_s");
    expect_honest(run.result.delay_open_s, t.delay_open_s, "delay_open_s");
    EXPECT_NEAR(run.result.delay_close_s.value, t.delay_close_s.value, 0.006);
}

// How many pulses the map phase gave.
static int map_pulses(const calibrate::SimRun& run) {
    int n = 0;
    for (const auto& d : run.drives)
        n += d.move.phase == calibrate::Phase::map && d.move.kind == calibrate::MoveKind::pulse;
    return n;
}

TEST(CalibrateSequence, ANoisyTransducerGetsASecondSweepOfTheMap) {
    // Seed 100 plant 7: the sensor's noise x4.67 (0.0093 bar a sample). With the map's one
    // sweep, (20)'s alpha and beta came out 7.7 % high (2.1 sd); the noise measured in the first
    // hold now gives it a second sweep, to the bottom of the range and back.
    const PopulationRun pr = run_population_plant(100, 7);
    calibrate::Result t;
    expect_done_within_goals(pr, t);
    if (HasFatalFailure()) return;
    const auto& run = pr.run;
    expect_honest(run.result.alpha, t.alpha, "alpha");
    EXPECT_GT(map_pulses(run), calibrate::CalibrateParams{}.map_points);
    EXPECT_LT(run.result.duration_s, calibrate::CalibrateParams{}.max_s - 15.0);
}

TEST(CalibrateSequence, AQuietTransducerSweepsTheMapOnce) {
    // Table II's transducer, 0.002 bar a sample: one sweep, as many pulses as [calibrate] asks.
    const auto run = calibrate::run_on_sim(model::PlantParams{}, {}, model::ReducedParams{});
    ASSERT_EQ(run.state, calibrate::RunState::done) << calibrate::abort_text(run.reason);
    EXPECT_EQ(map_pulses(run), calibrate::CalibrateParams{}.map_points);
}

TEST(CalibrateSequence, APulseFitInAnotherMinimumDoesNotTakeTheLag) {
    // Seed 31415 plant 9: one speed pulse's fit ended at a lag of 2.5 ms (the others 64-79 ms)
    // with 60 times the others' residuals and an sd that gave it most of the weight: the lag
    // 13.4 % short. Such a pulse is left out of the delays and the lag.
    const PopulationRun pr = run_population_plant(31415, 9);
    calibrate::Result t;
    expect_done_within_goals(pr, t);
    if (HasFatalFailure()) return;
    const auto& run = pr.run;
    expect_honest(run.result.lag_s, t.lag_s, "lag_s");
}

TEST(CalibrateSequence, MeasuresAPerturbedValveAndMount) {
    // K_m x1.4, the dead zone x0.75 with a breakaway 1.3 x the running one, other delays, a
    // larger accumulator, a faster pump and smaller nozzles: nothing like [design].
    model::PlantParams plant = model::perturbed(model::PlantParams{}, 1.4, 0.75);
    plant.motor.stiction_nm = 1.3 * plant.motor.coulomb_nm;
    plant.valve.delay_closing_s = 0.18;
    plant.valve.delay_opening_s = 0.27;
    plant.accumulator.gas_volume_l = 1.1;
    plant.pump.speed_rpm = 900;
    plant.nozzle.flow_lpm *= 0.8;
    plant.sensor.noise_bar = 0.006;
    plant.sensor.seed = 77;
    const auto run = calibrate::run_on_sim(plant, {}, model::ReducedParams{});
    ASSERT_EQ(run.state, calibrate::RunState::done) << calibrate::abort_text(run.reason) << " in "
                                                  << calibrate::phase_name(run.phase);
    expect_all(run.result, calibrate::truth_of(plant, run.result.lag_at_bar));
}

TEST(CalibrateSequence, WithoutTheAngleReferenceKmIsRelativeToTheDesign) {
    const model::PlantParams plant = model::perturbed(model::PlantParams{}, 1.5, 1.0);
    calibrate::CalibrateParams p;
    p.open_stop = false;
    const auto run = calibrate::run_on_sim(plant, p, model::ReducedParams{});
    ASSERT_EQ(run.state, calibrate::RunState::done) << calibrate::abort_text(run.reason) << " in "
                                                  << calibrate::phase_name(run.phase);
    EXPECT_FALSE(run.result.angle_reference);
    EXPECT_EQ(run.result.km_close.value, 1.71);  // the gauge: [design]'s K_m
    ASSERT_FALSE(run.result.notes.empty());
    // What does not depend on the angle's scale is still measured.
    const auto t = calibrate::truth_of(plant, run.result.lag_at_bar);
    expect_pct(run.result.c0_close, t.c0_close, 5, "c0_close");
    expect_pct(run.result.alpha, t.alpha, 5, "alpha");
    EXPECT_NEAR(run.result.delay_close_s.value, 0.23, 0.01);
    // The design it gives makes the same predictions: the ratio K_m / (x + gamma) is the
    // valve's, so the controllers behave the same.
    EXPECT_NEAR(run.result.km_open.value / run.result.km_close.value, 1.0, 0.05);
}

TEST(CalibrateSequence, AValveThatDoesNotMoveIsReported) {
    // A breakaway above the drive's 12 V: the valve never moves.
    model::PlantParams plant;
    plant.motor.coulomb_nm = plant.motor.stiction_nm = 1.5;  // c0 = c1 = 15 V
    const auto run = calibrate::run_on_sim(plant, {}, model::ReducedParams{});
    EXPECT_EQ(run.state, calibrate::RunState::aborted);
    EXPECT_EQ(run.reason, calibrate::AbortReason::no_movement);
}

TEST(CalibrateSequence, AbortStopsTheDriveAtOnce) {
    const model::PlantParams plant;
    model::EvaluationModel m(plant);
    calibrate::Sequence seq({}, 0.001);
    seq.arm();
    seq.reset(m.measured_pressure_pa());
    control::ControlInput in;
    bool driven = false;
    for (int k = 0; k < 4000 && !driven; ++k) {
        in.pressure_pa = m.measured_pressure_pa();
        const double u = seq.update(in);
        driven = u != 0.0;
        m.step(u, 0.001);
    }
    ASSERT_TRUE(driven);
    seq.abort(calibrate::AbortReason::operator_request);
    EXPECT_EQ(seq.state(), calibrate::RunState::aborted);
    EXPECT_EQ(seq.update(in), 0.0);
    EXPECT_EQ(seq.abort_reason(), calibrate::AbortReason::operator_request);
}

TEST(CalibrateSequence, ARegulationGapAbortsIt) {
    // The supervisor restarts its controller after a period without regulation: for the
    // sequence that means someone else had the valve.
    calibrate::Sequence seq({}, 0.001);
    seq.arm();
    seq.reset(2e5);
    EXPECT_EQ(seq.state(), calibrate::RunState::running);
    seq.reset(2e5);
    EXPECT_EQ(seq.state(), calibrate::RunState::aborted);
    EXPECT_EQ(seq.abort_reason(), calibrate::AbortReason::pressure_signal);
}

TEST(CalibrateSequence, LeavingThePressureLimitsAbortsIt) {
    calibrate::Sequence seq({}, 0.001);
    seq.arm();
    seq.reset(2e5);
    control::ControlInput in;
    in.pressure_pa = 2e5;
    for (int k = 0; k < 200; ++k)
        seq.update(in);
    in.pressure_pa = 6.5e5;  // above max_bar + 1
    seq.update(in);
    EXPECT_EQ(seq.state(), calibrate::RunState::aborted);
    EXPECT_EQ(seq.abort_reason(), calibrate::AbortReason::over_limit);
}

TEST(CalibrateSequence, FastStickyValvesKeepWithinTheLimits) {
    // The population's plants that left the limits: seed 2027 plant 4 and seed 4242 plant 8
    // (a breakaway twice the running friction, three times the noise) fell below min_bar in the
    // speed phase, an opening pulse sized from the line through two close voltages lasting
    // 0.6 s; seed 7 plant 6 (K_m x1.7) rose above max_bar in the coarse breakaway, each 60 ms
    // probe that broke away moving the pressure by nearly 0.9 bar, all of them up.
    const calibrate::CalibrateParams p;
    for (const auto& [seed, index] : {std::pair{2027, 4}, std::pair{4242, 8}}) {
        const auto plants = sim::population_plants(index + 1, static_cast<std::int64_t>(seed));
        const auto plant = sim::population_params(plants[static_cast<std::size_t>(index)], {});
        const auto run = calibrate::run_on_sim(plant, p, model::ReducedParams{});
        EXPECT_EQ(run.state, calibrate::RunState::done)
            << "seed " << seed << " plant " << index << ": " << calibrate::abort_text(run.reason)
            << " in " << calibrate::phase_name(run.phase);
        for (const auto& d : run.drives) {
            if (d.move.phase != calibrate::Phase::speed) continue;
            EXPECT_GE(d.extreme_bar, p.min_bar) << "seed " << seed << " plant " << index;
        }
    }
    const auto plants = sim::population_plants(7, 7);
    const auto run = calibrate::run_on_sim(sim::population_params(plants[6], {}), p,
                                           model::ReducedParams{});
    int probes = 0;
    for (const auto& d : run.drives)
        if (d.move.phase == calibrate::Phase::breakaway_close) {
            ++probes;
            EXPECT_LE(d.extreme_bar, p.max_bar) << "a closing probe of " << d.move.voltage_v << " V";
        }
    EXPECT_EQ(probes, p.probes);
    // It then left them in the angle reference's approach: closing from the open stop at
    // c1 + 0.3 V, 5 V above c0, the pressure came some 7 degrees late, above 5.3 bar. The
    // approach is now pulsed at voltage_max_v, as slow on average as the range's slope asks.
    EXPECT_EQ(run.state, calibrate::RunState::done)
        << calibrate::abort_text(run.reason) << " in " << calibrate::phase_name(run.phase);
    int approach = 0;
    for (const auto& d : run.drives)
        if (d.move.phase == calibrate::Phase::approach) {
            ++approach;
            EXPECT_LE(d.extreme_bar, 0.5 * (p.min_bar + p.max_bar)) << "the approach's peak";
            EXPECT_DOUBLE_EQ(d.move.voltage_v, p.voltage_max_v);
        }
    EXPECT_GT(approach, 10);
    EXPECT_TRUE(run.result.angle_reference);
}

// The evaluation model's mean pressure held at (20)'s angle for `bar`, relative to `bar`.
static double steady_error(const model::PlantParams& plant, double bar) {
    const model::ReducedParams red = model::reduce(plant, plant.nozzle.count);
    model::EvaluationModel m(plant);
    m.set_nozzles_open(plant.nozzle.count);
    const double s = std::sqrt(bar * 1e5);
    m.reset_steady((red.beta - red.gamma_deg * s) / (s - red.alpha));  // (20) inverted
    for (int k = 0; k < 3000; ++k)
        m.step(0.0, 0.001);
    double sum = 0.0;
    for (int k = 0; k < 4000; ++k) {
        m.step(0.0, 0.001);
        sum += m.measured_pressure_pa() * 1e-5;
    }
    return sum / 4000.0 / bar - 1.0;
}

TEST(CalibrateSequence, OnASmallChargeAndASlowPumpTheCircuitItselfDepartsFromTheMap) {
    // Why alpha misses on seed 2027 plant 14 and seed 31 plant 8 (docs/BENCHMARKS.md): held at
    // (20)'s angles, the circuit's mean pressure is off (20) by a per cent or two, unevenly over
    // 1-5 bar, where seed 1 plant 0 (a larger charge, a faster pump) keeps within 0.1 %.
    const auto plant_of = [](std::int64_t seed, int index) {
        const auto plants = sim::population_plants(index + 1, seed);
        return sim::population_params(plants[static_cast<std::size_t>(index)], {});
    };
    for (const double bar : {1.0, 3.0, 5.0})
        EXPECT_LT(std::abs(steady_error(plant_of(1, 0), bar)), 0.001) << bar << " bar";
    EXPECT_GT(steady_error(plant_of(2027, 14), 4.0), 0.01);
    EXPECT_GT(steady_error(plant_of(31, 8), 3.0), 0.015);
    EXPECT_LT(steady_error(plant_of(31, 8), 5.0), -0.03);
    // The pump's ripple does it: with a steady pump flow the same plants keep to (20).
    for (auto plant : {plant_of(2027, 14), plant_of(31, 8)}) {
        plant.pump.ripple = 0.0;
        for (const double bar : {3.0, 4.0, 5.0})
            EXPECT_LT(std::abs(steady_error(plant, bar)), 1e-4) << bar << " bar";
    }
}

TEST(CalibrateSequence, TheRippleMeanModelPredictsTheCircuitsHeldMean) {
    // What the map fit now counts (ripple_mean.hpp): the node simulated over the pump's periods
    // with the plant's own ripple frequency, lag and alpha gives the evaluation model's held
    // mean at (20)'s angles within 0.3 % of the pressure, where it departs by up to 5 %.
    const auto plant_of = [](std::int64_t seed, int index) {
        const auto plants = sim::population_plants(index + 1, seed);
        return sim::population_params(plants[static_cast<std::size_t>(index)], {});
    };
    for (const auto& [seed, index] : {std::pair{2027, 14}, std::pair{31, 8}, std::pair{1, 0}}) {
        const model::PlantParams plant = plant_of(seed, index);
        const model::ReducedParams red = model::reduce(plant, plant.nozzle.count);
        for (const double bar : {1.0, 2.0, 3.0, 4.0, 5.0}) {
            calibrate::RippleCircuit c;
            const calibrate::Result truth = calibrate::truth_of(plant, bar);
            c.ripple_hz = truth.ripple_hz.value;
            c.lag_s = truth.lag_s.value;
            c.lag_at_bar = bar;
            c.alpha_sqrt_bar = red.alpha / std::sqrt(1e5);
            const double r = calibrate::ripple_mean_ratio(std::sqrt(bar), c);
            const double circuit = steady_error(plant, bar);
            EXPECT_NEAR(r * r - 1.0, circuit, 0.003) << seed << "/" << index << " at " << bar;
        }
    }
}

TEST(CalibrateSequence, SmallChargesOnSlowPumpsAreMeasured) {
    // Seed 2027 plant 14 (0.30 L, 601 rpm): its held means are off (20) by up to 1.3 % with the
    // ripple, which the map fit carried out to alpha +5.8 % until it counted the ripple.
    const calibrate::CalibrateParams p;
    const auto plant_of = [](std::int64_t seed, int index) {
        const auto plants = sim::population_plants(index + 1, seed);
        return sim::population_params(plants[static_cast<std::size_t>(index)], {});
    };
    const model::PlantParams small = plant_of(2027, 14);
    const auto run = calibrate::run_on_sim(small, p, model::ReducedParams{});
    ASSERT_EQ(run.state, calibrate::RunState::done) << calibrate::abort_text(run.reason);
    const calibrate::Result truth = calibrate::truth_of(small, run.result.lag_at_bar);
    expect_all(run.result, truth);
    expect_pct(run.result.alpha, truth.alpha, 2, "alpha");
    // Seed 77 plant 0 (0.24 L, 525 rpm): a 26 ms lag, shorter than the sequence's window of two
    // ripple periods (114 ms), through which the fits saw it: lag -24 %, opening delay +16 ms.
    // Through one period: -6.2 % (the goal is 5 %) and +4.8 ms; with the pulses fitted again
    // with the ripple carried through the node at each pulse's pump phase: -4.7 % and +2.0 ms.
    const model::PlantParams smallest = plant_of(77, 0);
    const auto run2 = calibrate::run_on_sim(smallest, p, model::ReducedParams{});
    ASSERT_EQ(run2.state, calibrate::RunState::done) << calibrate::abort_text(run2.reason);
    const calibrate::Result truth2 = calibrate::truth_of(smallest, run2.result.lag_at_bar);
    expect_pct(run2.result.lag_s, truth2.lag_s, 5, "lag_s");
    ASSERT_TRUE(run2.result.delay_open_s.ok());
    EXPECT_NEAR(run2.result.delay_open_s.value, truth2.delay_open_s.value, 0.004);
}

TEST(CalibrateSequence, OnASmallChargeThePulsesLagDependsOnThePumpsPhase) {
    // Seed 77 plant 0 (0.24 L, 525 rpm: a 26 ms lag, the node's ripple about 40 % of the
    // pressure), without noise: one 40 ms pulse each way at 3 bar, the pump's shaft at four
    // phases. Fitted with a steady pump flow, the lag reads -40 % to +18 % with where in the
    // ripple the valve moved (the sequence's mean of such pulses: -6 %); carried through the
    // node at the pump's own phase, the ripple leaves lag and delay as they are.
    const auto plants = sim::population_plants(1, 77);
    model::PlantParams p = sim::population_params(plants[0], {});
    p.sensor.noise_bar = 0.0;
    const double ripple_hz = 2.0 * p.pump.speed_rpm / 60.0;
    const double a = model::reduce(p, p.nozzle.count).alpha / 316.227766;
    const auto W = static_cast<std::size_t>(std::lround(1000.0 / ripple_hz));
    const double dt = 0.001, t0 = 0.4, T = 0.04;
    double worst_steady = 0.0;
    for (const double shaft_rad : {0.0, 0.785, 1.571, 2.356}) {
        for (const double u : {12.0, -12.0}) {
            p.pump.phase_rad = shaft_rad;
            model::EvaluationModel m(p);
            m.set_nozzles_open(p.nozzle.count);
            m.reset_steady(m.steady_angle_deg(3.0e5));
            for (int k = 0; k < 1000; ++k)
                m.step(0.0, dt);  // the ripple settles
            const double phase0 = std::numbers::pi * ripple_hz * m.time_s() + shaft_rad;
            std::vector<double> y(1800);
            for (std::size_t i = 0; i < y.size(); ++i) {
                y[i] = m.measured_pressure_pa() * 1e-5;
                const double t = static_cast<double>(i) * dt;
                m.step(t >= t0 && t < t0 + T ? u : 0.0, dt);
            }
            std::vector<double> s = calibrate::moving_mean(y, W);
            for (auto& x : s)
                x = std::sqrt(x);
            const double h = u > 0 ? p.valve.delay_closing_s : p.valve.delay_opening_s;
            const auto steady = calibrate::fit_pulse_response(s, dt, W, t0, T, a);
            const auto rippled =
                calibrate::fit_pulse_response(s, dt, W, t0, T, a, &steady, ripple_hz, phase0);
            ASSERT_TRUE(steady.lag_s.ok() && rippled.lag_s.ok());
            const double at = steady.level_before.value, at_r = rippled.level_before.value;
            const double truth = calibrate::truth_of(p, at * at).lag_s.value;
            const double truth_r = calibrate::truth_of(p, at_r * at_r).lag_s.value;
            worst_steady = std::max(worst_steady, std::abs(steady.lag_s.value / truth - 1.0));
            EXPECT_NEAR(rippled.lag_s.value / truth_r, 1.0, 0.02) << shaft_rad << " rad, " << u << " V";
            EXPECT_NEAR(rippled.delay_s.value, h, 0.003) << shaft_rad << " rad, " << u << " V";
        }
    }
    EXPECT_GT(worst_steady, 0.15);
}

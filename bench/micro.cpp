#include "micro.hpp"

#include <benchmark/benchmark.h>

#include "control/paper_smc.hpp"
#include "control/sprayd_controller.hpp"
#include "model/evaluation_model.hpp"
#include "model/reduced_model.hpp"

namespace sprayd::bench {

namespace {

// One simulated second of the evaluation model at the 1 kHz control period, valve moving.
// The "real_time_factor" counter is simulated seconds per wall-clock second.
void BM_EvaluationModelSecond(benchmark::State& state) {
    model::EvaluationModel plant{model::PlantParams{}};
    plant.reset_steady(plant.steady_angle_deg(2.0e5));
    double u = 6.0;
    for (auto _ : state) {
        for (int k = 0; k < 1000; ++k) {
            if (k % 250 == 0) u = -u;  // keep the valve moving: friction events, both delays
            plant.step(u, 0.001);
        }
        benchmark::DoNotOptimize(plant.measured_pressure_pa());
    }
    state.counters["real_time_factor"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EvaluationModelSecond)->Unit(benchmark::kMicrosecond);

void BM_ReducedModelSecond(benchmark::State& state) {
    model::ReducedModel plant{model::ReducedParams{}};
    double u = 6.0;
    for (auto _ : state) {
        for (int k = 0; k < 1000; ++k) {
            if (k % 250 == 0) u = -u;
            plant.step(u, 0.001);
        }
        benchmark::DoNotOptimize(plant.measured_pressure_pa());
    }
    state.counters["real_time_factor"] =
        benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ReducedModelSecond)->Unit(benchmark::kMicrosecond);

// One update() of the paper's controller, with h-hat = 0 (the default) or a history delay.
void BM_PaperSmcUpdate(benchmark::State& state) {
    control::PaperSmcParams p;
    p.hhat_s = static_cast<double>(state.range(0)) * 1e-3;
    control::PaperSmc c(p, 0.001);
    c.reset(2.0e5);
    control::ControlInput in;
    in.setpoint_pa = 3.0e5;
    double pressure = 2.0e5;
    for (auto _ : state) {
        in.pressure_pa = pressure;
        benchmark::DoNotOptimize(c.update(in));
        pressure += 1.0;  // a changing measurement, as in the loop
        if (pressure > 3.2e5) pressure = 2.0e5;
    }
}
BENCHMARK(BM_PaperSmcUpdate)->Arg(0)->Arg(150)->Unit(benchmark::kNanosecond);

// One update() of sprayd's own controller, following a moving measurement.
void BM_SpraydUpdate(benchmark::State& state) {
    control::SpraydController c(control::SpraydParams{}, 0.001);
    c.reset(2.0e5);
    control::ControlInput in;
    in.setpoint_pa = 3.0e5;
    in.nozzles_open = 48;
    in.nozzles_total = 48;
    double pressure = 2.0e5;
    for (auto _ : state) {
        in.pressure_pa = pressure;
        benchmark::DoNotOptimize(c.update(in));
        pressure += 1.0;
        if (pressure > 3.2e5) pressure = 2.0e5;
    }
}
BENCHMARK(BM_SpraydUpdate)->Unit(benchmark::kNanosecond);

}  // namespace

int run_micro(int argc, char** argv) {
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}

}  // namespace sprayd::bench

#include "calibrate/sim_run.hpp"

#include <algorithm>

#include "calibrate/sequence.hpp"
#include "model/evaluation_model.hpp"

namespace sprayd::calibrate {

SimRun run_on_sim(const model::PlantParams& plant, const CalibrateParams& p,
                  const model::ReducedParams& design, double start_bar,
                  const control::SafetyParams& safety) {
    constexpr double kDt = 0.001;
    model::EvaluationModel m(plant);
    m.set_nozzles_open(plant.nozzle.count);
    m.reset_steady(m.steady_angle_deg(start_bar * 1e5));
    Sequence seq(p, kDt);
    control::Supervisor sup(safety, control::RegulationParams{}, rate::NozzleRating{});
    sup.set_controller(&seq);
    sup.set_mode(control::Mode::pressure);
    sup.set_sections(~0u);
    seq.arm();
    SimRun out;
    out.start_bar = start_bar;
    out.min_bar = out.max_bar = start_bar;
    const auto limit = static_cast<long>(p.max_s / kDt) + 10;
    for (long k = 0; k < limit; ++k) {
        control::SupervisorInput in;
        in.t_s = static_cast<double>(k) * kDt;
        in.dt_s = kDt;
        in.pressure_pa = m.measured_pressure_pa();
        in.nozzles_total = m.nozzles_total();
        in.nozzles_for_sections = m.nozzles_open();
        const control::SupervisorOutput o = sup.step(in);
        out.min_bar = std::min(out.min_bar, in.pressure_pa * 1e-5);
        out.max_bar = std::max(out.max_bar, in.pressure_pa * 1e-5);
        m.step(o.voltage_v, kDt);
        if (seq.state() == RunState::done || seq.state() == RunState::aborted) break;
    }
    out.state = seq.state();
    out.reason = seq.abort_reason();
    out.phase = seq.phase();
    if (out.state == RunState::done) out.result = identify(seq.record(), design);
    return out;
}

}  // namespace sprayd::calibrate

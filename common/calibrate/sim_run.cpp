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
    const Record& rec = seq.record();
    const auto window = std::max<std::size_t>(1, rec.window);
    auto mean_at = [&](std::size_t i) {
        const std::size_t from = i + 1 >= window ? i + 1 - window : 0;
        double sum = 0.0;
        for (std::size_t j = from; j <= i; ++j)
            sum += rec.pressure_pa[j];
        return sum / static_cast<double>(i + 1 - from) * 1e-5;
    };
    for (std::size_t k = 0; k < rec.moves.size(); ++k) {
        const Move& mv = rec.moves[k];
        if (mv.start >= rec.samples) break;
        const std::size_t next = k + 1 < rec.moves.size() ? rec.moves[k + 1].start : rec.samples;
        SimRun::Drive d{mv, mean_at(mv.start), mean_at(mv.start)};
        for (std::size_t i = mv.start; i < std::min(next, rec.samples); ++i)
            d.extreme_bar = mv.voltage_v > 0 ? std::max(d.extreme_bar, mean_at(i))
                                             : std::min(d.extreme_bar, mean_at(i));
        out.drives.push_back(d);
    }
    if (out.state == RunState::done) out.result = identify(seq.record(), design);
    return out;
}

}  // namespace sprayd::calibrate

#include "calibrate_command.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calibrate/sim_run.hpp"
#include "sim/control_benchmark.hpp"

namespace sprayd::bench {

using nlohmann::json;

namespace {

struct Field {
    const char* key;
    calibrate::Estimate calibrate::Result::*member;
    bool absolute_ms;  // delays: the error in ms (goal 10 ms), others in % (goal 5 %)
};
const Field kFields[] = {
    {"km_close", &calibrate::Result::km_close, false},
    {"km_open", &calibrate::Result::km_open, false},
    {"c0_close", &calibrate::Result::c0_close, false},
    {"c1_close", &calibrate::Result::c1_close, false},
    {"c0_open", &calibrate::Result::c0_open, false},
    {"c1_open", &calibrate::Result::c1_open, false},
    {"delay_close_s", &calibrate::Result::delay_close_s, true},
    {"delay_open_s", &calibrate::Result::delay_open_s, true},
    {"lag_s", &calibrate::Result::lag_s, false},
    {"alpha", &calibrate::Result::alpha, false},
    {"beta", &calibrate::Result::beta, false},
    {"gamma", &calibrate::Result::gamma, false},
    {"ripple_hz", &calibrate::Result::ripple_hz, false},
};

struct Steps {
    int settled = 0, total = 0;
    double settle_sum_s = 0.0;
    double iae = 0.0;
};

Steps steps_of(const sim::PopulationRun& r) {
    Steps s;
    for (const auto& v : r.settle_s) {
        ++s.total;
        if (v) ++s.settled, s.settle_sum_s += *v;
    }
    s.iae = r.iae_bar_s;
    return s;
}

Steps run_steps(int plant, const model::ReducedParams& design, const CalibrateBenchOptions& o) {
    sim::BenchmarkOptions b;
    b.seed = o.seed;
    b.only_plant = plant;
    b.quick = o.quick;
    b.jobs = 1;
    auto& c = b.controllers;
    c.paper_smc.design = c.paper_smc_tuned.design = c.pid.design = c.valvecal.design =
        c.sprayd.design = design;
    sim::PopulationDetail d;
    sim::run_population({"sprayd"}, b, &d);
    return steps_of(d.runs.at(0).at(0));
}

}  // namespace

void add_calibrate_bench(CLI::App& app, CalibrateBenchOptions& opt) {
    auto* c = app.add_subcommand(
        "calibrate",
        "The commissioning sequence on the population's plants: estimates against the truth, "
        "and the steps with the identified design against Table II");
    c->add_option("--plants", opt.plants, "How many plants of the draw")->check(CLI::Range(1, 1000));
    c->add_option("--first", opt.first, "The first plant of the draw")->check(CLI::Range(0, 100000));
    c->add_option("--seed", opt.seed, "The population's seed");
    c->add_flag("!--no-control", opt.control, "Only the estimates, not the steps");
    c->add_flag("--quick", opt.quick, "The population's short holds for the steps");
    c->add_flag("!--no-open-stop", opt.open_stop, "Without the angle reference");
    c->add_flag("--json", opt.json, "One JSON object per plant, then the summary");
}

int run_calibrate_bench(const CalibrateBenchOptions& o) {
    const model::PlantParams nominal;
    const model::ReducedParams table2;
    calibrate::CalibrateParams cp;
    cp.open_stop = o.open_stop;
    const auto plants = sim::population_plants(o.first + o.plants, o.seed);
    std::vector<std::vector<double>> errors(std::size(kFields));
    std::vector<std::vector<double>> z(std::size(kFields));  // |error| / sd
    int done = 0, within_all = 0;
    Steps ident_total, table_total;
    if (!o.json) {
        std::printf("| plant | run |");
        for (const auto& f : kFields)
            std::printf(" %s |", f.key);
        std::printf(o.control ? " steps settled: identified / Table II | mean settle s | IAE bar s |\n"
                              : "\n");
        std::printf("|---|---|");
        for (std::size_t k = 0; k < std::size(kFields); ++k)
            std::printf("---|");
        std::printf(o.control ? "---|---|---|\n" : "\n");
    }
    for (int i = o.first; i < o.first + o.plants; ++i) {
        const model::PlantParams p = sim::population_params(plants[static_cast<std::size_t>(i)], nominal);
        const calibrate::SimRun run = calibrate::run_on_sim(p, cp, table2);
        const sim::PopulationPlant& pp = plants[static_cast<std::size_t>(i)];
        json row = {{"plant", i},
                    {"factors", {{"km", pp.km_scale}, {"coulomb", pp.coulomb_scale},
                                 {"stiction_ratio", pp.stiction_ratio},
                                 {"delay_closing_s", pp.delay_closing_s},
                                 {"delay_opening_s", pp.delay_opening_s},
                                 {"gas_volume_l", pp.gas_volume_l}, {"pump_rpm", pp.pump_rpm},
                                 {"nozzle_flow", pp.nozzle_flow_scale}, {"noise", pp.noise_scale}}},
                    {"state", calibrate::run_state_name(run.state)},
                    {"reason", calibrate::abort_text(run.reason)}};
        // The angle reference's approach: how many drives, and the highest pressure it reached.
        int approach_drives = 0;
        double approach_peak_bar = 0.0;
        for (const auto& d : run.drives)
            if (d.move.phase == calibrate::Phase::approach) {
                ++approach_drives;
                approach_peak_bar = std::max(approach_peak_bar, d.extreme_bar);
            }
        row["approach"] = {{"drives", approach_drives}, {"peak_bar", approach_peak_bar}};
        std::string line = "| " + std::to_string(i) + " | " +
                           std::string(calibrate::run_state_name(run.state)) + " |";
        bool all = run.state == calibrate::RunState::done;
        if (run.state == calibrate::RunState::done) {
            ++done;
            row["duration_s"] = run.result.duration_s;
            const calibrate::Result truth = calibrate::truth_of(p, run.result.lag_at_bar);
            for (std::size_t k = 0; k < std::size(kFields); ++k) {
                const Field& f = kFields[k];
                const calibrate::Estimate& e = run.result.*(f.member);
                const calibrate::Estimate& t = truth.*(f.member);
                char b[48];
                if (!e.ok()) {
                    all = false;
                    std::snprintf(b, sizeof b, " refused |");
                    row[f.key] = nullptr;
                } else {
                    const double err = f.absolute_ms ? (e.value - t.value) * 1000.0
                                                     : 100.0 * (e.value - t.value) / t.value;
                    errors[k].push_back(err);
                    if (e.sd > 0.0) z[k].push_back(std::abs(e.value - t.value) / e.sd);
                    all = all && std::abs(err) <= (f.absolute_ms ? 10.0 : 5.0);
                    std::snprintf(b, sizeof b, " %+.1f%s |", err, f.absolute_ms ? " ms" : " %");
                    row[f.key] = {{"value", e.value}, {"sd", e.sd}, {"truth", t.value}, {"error", err}};
                }
                line += b;
            }
            if (o.control) {
                const Steps a = run_steps(i, calibrate::design_from(run.result, table2), o);
                const Steps b = run_steps(i, table2, o);
                ident_total.settled += a.settled, ident_total.total += a.total;
                table_total.settled += b.settled, table_total.total += b.total;
                ident_total.settle_sum_s += a.settle_sum_s, table_total.settle_sum_s += b.settle_sum_s;
                ident_total.iae += a.iae, table_total.iae += b.iae;
                char c[160];
                std::snprintf(c, sizeof c, " %d/%d / %d/%d | %.2f / %.2f | %.2f / %.2f |", a.settled,
                              a.total, b.settled, b.total,
                              a.settled ? a.settle_sum_s / a.settled : 0.0,
                              b.settled ? b.settle_sum_s / b.settled : 0.0, a.iae, b.iae);
                line += c;
                row["steps"] = {{"identified", {{"settled", a.settled}, {"of", a.total},
                                                 {"settle_sum_s", a.settle_sum_s}, {"iae", a.iae}}},
                                {"table2", {{"settled", b.settled}, {"of", b.total},
                                            {"settle_sum_s", b.settle_sum_s}, {"iae", b.iae}}}};
            }
        } else {
            line += " " + std::string(calibrate::abort_text(run.reason)) + " in " +
                    std::string(calibrate::phase_name(run.phase)) + " |";
            row["phase"] = calibrate::phase_name(run.phase);
            json last = json::array();  // the last drives: what took the pressure out
            const auto& dr = run.drives;
            for (std::size_t k = dr.size() > 4 ? dr.size() - 4 : 0; k < dr.size(); ++k)
                last.push_back({{"phase", calibrate::phase_name(dr[k].move.phase)},
                                {"voltage_v", dr[k].move.voltage_v},
                                {"drive_s", static_cast<double>(dr[k].move.end - dr[k].move.start) * 0.001},
                                {"start_bar", dr[k].start_bar},
                                {"extreme_bar", dr[k].extreme_bar}});
            row["last_drives"] = last;
        }
        if (all) ++within_all;
        if (o.json)
            std::printf("%s\n", row.dump().c_str());
        else
            std::printf("%s\n", line.c_str());
        std::fflush(stdout);
    }
    json summary = {{"plants", o.plants}, {"done", done}, {"all_within_goal", within_all}};
    if (!o.json)
        std::printf("\n| estimate | goal | within | max abs error | mean abs error | error within 2 sd "
                    "| within 3 sd |\n|---|---|---|---|---|---|---|\n");
    for (std::size_t k = 0; k < std::size(kFields); ++k) {
        const auto& v = errors[k];
        const double goal = kFields[k].absolute_ms ? 10.0 : 5.0;
        int within = 0;
        double mx = 0.0, sum = 0.0;
        for (double e : v) {
            within += std::abs(e) <= goal;
            mx = std::max(mx, std::abs(e));
            sum += std::abs(e);
        }
        const double mean = v.empty() ? 0.0 : sum / static_cast<double>(v.size());
        const auto z2 = std::count_if(z[k].begin(), z[k].end(), [](double x) { return x <= 2.0; });
        const auto z3 = std::count_if(z[k].begin(), z[k].end(), [](double x) { return x <= 3.0; });
        summary[kFields[k].key] = {{"within", within}, {"of", v.size()}, {"max_abs", mx},
                                   {"mean_abs", mean}, {"within_2sd", z2}, {"within_3sd", z3}};
        if (!o.json)
            std::printf("| %s | %s | %d/%zu | %.2f%s | %.2f%s | %ld/%zu | %ld/%zu |\n", kFields[k].key,
                        kFields[k].absolute_ms ? "10 ms" : "5 %", within, v.size(), mx,
                        kFields[k].absolute_ms ? " ms" : " %", mean, kFields[k].absolute_ms ? " ms" : " %",
                        static_cast<long>(z2), z[k].size(), static_cast<long>(z3), z[k].size());
    }
    if (o.control) {
        summary["steps"] = {{"identified_settled", ident_total.settled}, {"table2_settled", table_total.settled},
                            {"of", ident_total.total}, {"identified_iae", ident_total.iae},
                            {"table2_iae", table_total.iae}};
        if (!o.json)
            std::printf("\nsteps settled: identified design %d/%d (mean %.2f s, IAE %.2f bar s), Table II "
                        "design %d/%d (mean %.2f s, IAE %.2f bar s)\n",
                        ident_total.settled, ident_total.total,
                        ident_total.settled ? ident_total.settle_sum_s / ident_total.settled : 0.0,
                        ident_total.iae, table_total.settled, table_total.total,
                        table_total.settled ? table_total.settle_sum_s / table_total.settled : 0.0,
                        table_total.iae);
    }
    if (o.json) std::printf("%s\n", summary.dump().c_str());
    return 0;
}

}  // namespace sprayd::bench

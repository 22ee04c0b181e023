#include "control_command.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "config/settings.hpp"
#include "control/registry.hpp"
#include "sim/control_benchmark.hpp"
#include "sim/metrics.hpp"

namespace sprayd::bench {

namespace {

bool ends_with(std::string_view s, std::string_view tail) {
    return s.size() >= tail.size() && s.substr(s.size() - tail.size()) == tail;
}

std::string cell(const std::optional<double>& v, std::string_view name) {
    if (!v) return ends_with(name, "_s") ? "never" : "-";
    char buf[64];
    if (ends_with(name, "_s"))
        std::snprintf(buf, sizeof buf, "%.3f", *v);
    else if (ends_with(name, "_pct"))
        std::snprintf(buf, sizeof buf, "%+.2f", *v);
    else if (name.find("ratio") != std::string_view::npos)
        std::snprintf(buf, sizeof buf, "%.2f", *v);
    else if (ends_with(name, "_per_s"))
        std::snprintf(buf, sizeof buf, "%.2f", *v);
    else if (ends_with(name, "_bar_s") || ends_with(name, "_ha"))
        std::snprintf(buf, sizeof buf, "%.4f", *v);
    else
        std::snprintf(buf, sizeof buf, "%g", *v);
    return buf;
}

// The fixed figures first, then the scenario's own, in the order the benchmark gives them.
std::vector<sim::NamedMetric> figures(const sim::BenchmarkResult& r) {
    std::vector<sim::NamedMetric> f = {{"settle_s", r.settle_s},
                                       {"overshoot_pct", r.overshoot_pct},
                                       {"steady_state_error_pct", r.steady_state_error_pct},
                                       {"reversals_per_s", r.reversals_per_s},
                                       {"iae_bar_s", r.iae_bar_s}};
    f.insert(f.end(), r.extra.begin(), r.extra.end());
    return f;
}

void print_table(std::string_view scenario, const std::vector<sim::BenchmarkResult>& results) {
    std::printf("\n### %.*s\n\n| controller |", static_cast<int>(scenario.size()), scenario.data());
    const auto head = figures(results.front());
    for (const auto& m : head)
        std::printf(" %s |", m.name.c_str());
    std::printf("\n| --- |");
    for (std::size_t i = 0; i < head.size(); ++i)
        std::printf(" ---: |");
    std::printf("\n");
    for (const auto& r : results) {
        std::printf("| %s |", r.controller.c_str());
        for (const auto& m : figures(r))
            std::printf(" %s |", cell(m.value, m.name).c_str());
        std::printf("\n");
    }
}

nlohmann::ordered_json to_json(std::string_view scenario,
                               const std::vector<sim::BenchmarkResult>& rs) {
    nlohmann::ordered_json out = {{"scenario", scenario},
                                  {"results", nlohmann::ordered_json::array()}};
    for (const auto& r : rs) {
        nlohmann::ordered_json e = {{"controller", r.controller}};
        for (const auto& m : figures(r)) {
            // "iae" is in bar s (the field name); a figure that never happened is null.
            const std::string key = m.name == "iae_bar_s" ? "iae" : m.name;
            e[key] = m.value ? nlohmann::ordered_json(*m.value) : nlohmann::ordered_json(nullptr);
        }
        out["results"].push_back(e);
    }
    return out;
}

std::string ratio_cell(const std::optional<double>& settle_s,
                       const std::optional<double>& oracle_s) {
    const auto r = sim::settle_ratio(settle_s, oracle_s);
    if (!r) return "-";
    if (!std::isfinite(*r)) return "never";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", *r);
    return buf;
}

std::string error_cell(const std::optional<double>& e) {
    if (!e) return "-";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%+.1f%s", *e, sim::stuck(e) ? "!" : "");
    return buf;
}

// One line per plant and controller: the plant's factors, then each step's settle time as a
// ratio to the oracle's, each step's and ramp's error 10 s after ("!": stuck), the ramps'
// tracking errors and the field's area within +-5 %.
void print_population_detail(const sim::PopulationDetail& d) {
    std::printf(
        "\nplant km coulomb stiction_ratio delay_closing_s delay_opening_s gas_volume_l "
        "pump_rpm nozzle_flow sections noise controller");
    for (const auto& st : sim::population_steps())
        std::printf(" ratio_%g-%g", st.from_bar, st.to_bar);
    for (const auto& st : sim::population_steps())
        std::printf(" err10_%g-%g", st.from_bar, st.to_bar);
    for (const auto& rp : sim::population_ramps())
        std::printf(" ramp_%g-%g@%g err10", rp.from_bar, rp.to_bar, rp.bar_per_s);
    std::printf(" area5_pct reversals_per_s overpressure_runs field_overpressure\n");
    const std::size_t oracle = d.controllers.size() - 1;
    for (std::size_t p = 0; p < d.plants.size(); ++p) {
        const auto& pl = d.plants[p];
        for (std::size_t c = 0; c < d.controllers.size(); ++c) {
            const auto& r = d.runs[p][c];
            std::printf("%d %.2f %.2f %.2f %.3f %.3f %.2f %.0f %.2f %d %.2f %s", pl.index,
                        pl.km_scale, pl.coulomb_scale, pl.stiction_ratio, pl.delay_closing_s,
                        pl.delay_opening_s, pl.gas_volume_l, pl.pump_rpm, pl.nozzle_flow_scale,
                        pl.sections_open, pl.noise_scale, r.controller.c_str());
            for (std::size_t i = 0; i < r.settle_s.size(); ++i)
                std::printf(" %s",
                            ratio_cell(r.settle_s[i], d.runs[p][oracle].settle_s[i]).c_str());
            for (const auto& e : r.step_error_pct)
                std::printf(" %s", error_cell(e).c_str());
            for (std::size_t i = 0; i < r.ramp_error_pct.size(); ++i)
                std::printf(" %.2f %s", r.ramp_error_pct[i],
                            error_cell(r.ramp_end_error_pct[i]).c_str());
            std::printf(" %.1f %.2f %d %d\n", r.area_within_5_pct,
                        r.quiet_s > 0.0 ? r.reversals / r.quiet_s : 0.0, r.overpressure_runs,
                        r.field_overpressure ? 1 : 0);
        }
    }
}

void write_trace(const std::filesystem::path& file, const std::vector<sim::TracePoint>& tr) {
    std::ofstream out(file);
    if (!out) throw std::runtime_error("cannot write the trace " + file.string());
    out << "t,setpoint_bar,pressure_bar,valve_deg,voltage_v,nozzles_open,speed_kmh,rate_lha\n";
    char buf[160];
    for (const auto& p : tr) {
        std::snprintf(buf, sizeof buf, "%.3f,%.4f,%.5f,%.4f,%.3f,%d,%.3f,%.2f\n", p.t_s,
                      p.setpoint_bar, p.pressure_bar, p.valve_deg, p.voltage_v, p.nozzles_open,
                      p.speed_kmh, p.rate_lha);
        out << buf;
    }
}

}  // namespace

void add_control_command(CLI::App& app, ControlOptions& opt) {
    std::vector<std::string> scenarios, controllers;
    for (auto s : sim::control_scenario_names())
        scenarios.emplace_back(s);
    for (auto c : control::benchmark_controller_names())
        controllers.emplace_back(c);
    auto* c = app.add_subcommand(
        "control",
        "Control quality on the evaluation model (ripple, both delays, dead zone): every "
        "controller on the same scenarios with the same seed, as a markdown table (or JSON). "
        "Scenarios: step (2 -> 3 -> 2 bar), sections (a 6-section boom switching at 3 bar), "
        "field (rate mode over a field run), robust (step over a grid of K_m, dead zone and "
        "delays), population (random plants over the range of real sprayers: steps, ramps and "
        "the field run on each, against the oracle on the same plant).");
    c->add_option("--scenario", opt.scenarios,
                  "Scenarios to run (default: step, sections, field, robust)")
        ->check(CLI::IsMember(scenarios));
    c->add_option("--controller", opt.controllers, "Controllers to compare (default: all)")
        ->check(CLI::IsMember(controllers));
    c->add_option("--seed", opt.seed,
                  "Seed of the sensor noise (population: and of the plants), the same for every "
                  "controller")
        ->capture_default_str();
    c->add_option("--plants", opt.plants, "population: how many plants to draw")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    c->add_option("--plant", opt.plant,
                  "population: only plant I of the draw (the same plant as in the full run, "
                  "numbered from 0 as --detail prints them)")
        ->check(CLI::Range(0, 99999));
    c->add_option("--jobs", opt.jobs,
                  "population: worker threads (default: one per core; the figures do not "
                  "depend on it)")
        ->check(CLI::Range(1, 256));
    c->add_flag("--quick", opt.quick,
                "Short holds, a short field run and the corners of the robust grid (seconds, "
                "for tests; population: the short field run only)");
    c->add_flag("--json", opt.json,
                "One JSON object per scenario and line: {\"scenario\", \"results\": [...]}");
    c->add_flag("--detail", opt.detail,
                "robust: also print every grid point's settle times, one line per point; "
                "population: every plant and every controller's run on it");
    c->add_option("--config", opt.config,
                  "A sprayd.toml: its [plant] tables are the true plant every controller runs on "
                  "(robust and population perturb it), its [design] and [controller.*] tables "
                  "the controllers' design and gains")
        ->check(CLI::ExistingFile);
    c->add_option("--trace-dir", opt.trace_dir,
                  "Also write every run (but robust) as CSV to DIR/SCENARIO_CONTROLLER.csv, "
                  "one row per 5 ms, for scripts/plots (population: "
                  "DIR/population_PLANT_CONTROLLER_RUN.csv; use it with --plant)");
}

int run_control(const ControlOptions& opt) {
    std::vector<std::string> scenarios = opt.scenarios, controllers = opt.controllers;
    if (scenarios.empty())
        for (auto s : sim::control_scenario_names())
            if (s != "population") scenarios.emplace_back(s);
    if (controllers.empty())
        for (auto c : control::benchmark_controller_names())
            controllers.emplace_back(c);
    if (!opt.trace_dir.empty()) std::filesystem::create_directories(opt.trace_dir);

    sim::BenchmarkOptions bo;
    bo.quick = opt.quick;
    bo.seed = opt.seed;
    bo.plants = opt.plants;
    bo.only_plant = opt.plant;
    bo.jobs = opt.jobs;
    if (!opt.trace_dir.empty()) bo.trace_every = 5;
    if (!opt.config.empty()) {
        const config::ModelSettings ms = config::load_model_settings(opt.config);
        bo.plant = ms.plant;
        bo.controllers = ms.controllers;
    }
    const auto start = std::chrono::steady_clock::now();
    if (!opt.json)
        std::printf("spraybench control: evaluation model%s%s, seed %lld%s\n",
                    opt.config.empty() ? "" : " from ", opt.config.c_str(),
                    static_cast<long long>(opt.seed), opt.quick ? ", quick" : "");
    for (const auto& s : scenarios) {
        std::vector<sim::BenchmarkResult> results;
        if (s == "population") {
            sim::PopulationDetail detail;
            results = sim::run_population(controllers, bo, &detail);
            if (opt.detail) print_population_detail(detail);
            if (!opt.trace_dir.empty())
                for (std::size_t p = 0; p < detail.plants.size(); ++p)
                    for (const auto& run : detail.runs[p])
                        for (const auto& [name, trace] : run.traces)
                            write_trace(
                                std::filesystem::path(opt.trace_dir) /
                                    ("population_" + std::to_string(detail.plants[p].index) + "_" +
                                     run.controller + "_" + name + ".csv"),
                                trace);
        }
        for (const auto& c : s == "population" ? std::vector<std::string>{} : controllers) {
            std::vector<sim::TracePoint> trace;
            const bool traced = !opt.trace_dir.empty() && s != "robust";
            results.push_back(sim::run_control_scenario(s, c, bo, traced ? &trace : nullptr, 5));
            if (traced)
                write_trace(std::filesystem::path(opt.trace_dir) / (s + "_" + c + ".csv"), trace);
        }
        if (opt.detail && s == "robust") {
            std::printf(
                "\ncontroller km_scale deadzone_scale delay_closing_s delay_opening_s "
                "settle_up_s settle_down_s error_pct\n");
            for (const auto& c : controllers)
                for (const auto& g : sim::robust_grid(opt.quick)) {
                    const auto one = sim::run_robust_point(g, c, bo);
                    std::printf("%s %.1f %.1f %.2f %.2f %s %s %+.2f\n", c.c_str(), g.km_scale,
                                g.deadzone_scale, g.delay_closing_s, g.delay_opening_s,
                                cell(one.extra[0].value, "_s").c_str(),
                                cell(one.extra[1].value, "_s").c_str(), one.steady_state_error_pct);
                }
        }
        if (opt.json)
            std::printf("%s\n", to_json(s, results).dump().c_str());
        else
            print_table(s, results);
        std::fflush(stdout);
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "spraybench control: %.1f s\n", secs);
    return 0;
}

}  // namespace sprayd::bench

#include "sim_command.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>

#include "config/settings.hpp"
#include "control/registry.hpp"
#include "model/evaluation_model.hpp"
#include "model/reduced_model.hpp"
#include "sim/closed_loop.hpp"
#include "sim/metrics.hpp"

namespace sprayd::bench {

namespace {
constexpr double kPa = 1e5;

struct Step {
    double from_bar;
    double to_bar;
};

// The whole of `s` as a number; std::invalid_argument if anything is left over.
double whole_number(const std::string& s) {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size()) throw std::invalid_argument("");
    return v;
}

Step parse_step(const std::string& s) {
    const auto colon = s.find(':');
    try {
        if (colon == std::string::npos) {
            const double v = whole_number(s);
            return {v, v};
        }
        return {whole_number(s.substr(0, colon)), whole_number(s.substr(colon + 1))};
    } catch (const std::logic_error&) {
        throw CLI::ValidationError("--step", "\"" + s + "\" is not A:B in bar (e.g. 2:3)");
    }
}
struct Pulse {
    double voltage_v;
    double duration_s;
};

Pulse parse_pulse(const std::string& s) {
    const auto colon = s.find(':');
    try {
        if (colon == std::string::npos) throw std::invalid_argument("");
        const double v = whole_number(s.substr(0, colon));
        const double ms = whole_number(s.substr(colon + 1));
        if (ms < 0.0 || std::abs(v) > 48.0) throw std::invalid_argument("");
        return {v, ms * 1e-3};
    } catch (const std::logic_error&) {
        throw CLI::ValidationError("--pulse", "\"" + s +
                                                  "\" is not V:MS (volts within +-48, then "
                                                  "milliseconds, e.g. 14:134 or -14:54)");
    }
}
}  // namespace

void add_sim_command(CLI::App& app, SimOptions& opt) {
    auto* sim = app.add_subcommand(
        "sim",
        "One run on the evaluation model, printed as CSV "
        "(t,setpoint_bar,pressure_bar,valve_deg,voltage_v). The set-point steps from A to "
        "B bar at t = 1 s; the run starts in steady state at A (or 2 bar).");
    sim->add_option("--controller", opt.controller, "Controller for a closed-loop run")
        ->capture_default_str();
    sim->add_option("--plant", opt.plant, "full: evaluation model (1)-(14); reduced: (16)-(20)")
        ->check(CLI::IsMember({"full", "reduced"}))
        ->capture_default_str();
    sim->add_option("--step", opt.step, "Set-point A:B in bar, stepping at t = 1 s")
        ->capture_default_str();
    auto* hold = sim->add_option("--hold-deg", opt.hold_deg,
                                 "No controller: the valve held at X degrees (the static map)");
    auto* volt = sim->add_option("--voltage", opt.voltage_v,
                                 "No controller: V volts on the motor from t = 1 s (open loop)")
                     ->check(CLI::Range(-48.0, 48.0));
    auto* pulse = sim->add_option("--pulse", opt.pulses,
                                  "No controller: V:MS, V volts for MS ms, one after the other "
                                  "from t = 1 s, then 0 V (repeat it for a sequence); the "
                                  "summary gives the settle time at B of --step A:B");
    hold->excludes(volt);
    pulse->excludes(hold);
    pulse->excludes(volt);
    sim->add_option("--initial-deg", opt.initial_deg, "Starting valve angle, degrees")
        ->check(CLI::Range(-360.0, 360.0));
    sim->add_option("--duration", opt.duration_s, "Length of the run, s")
        ->check(CLI::Range(0.001, 86400.0))
        ->capture_default_str();
    sim->add_option("--every", opt.every_ms, "Print one row every N ms")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    sim->add_option("--nozzles", opt.nozzles, "Open nozzles (default: all)")
        ->check(CLI::Range(0, 1000));
    sim->add_option("--E", opt.E, "Observer gain E, 1/s (paper-smc)")
        ->check(CLI::Range(0.0, 1000.0));
    sim->add_option("--a", opt.a, "Attraction rate a, 1/s (paper-smc)")
        ->check(CLI::Range(0.0, 1000.0));
    sim->add_option("--hhat", opt.hhat, "Delay estimate h-hat, s (paper-smc)")
        ->check(CLI::Range(0.0, 1.0));
    sim->add_option("--config", opt.config,
                    "A sprayd.toml whose [plant], [design] and "
                    "[controller] tables replace the defaults")
        ->check(CLI::ExistingFile);
    sim->add_flag("--csv", opt.csv_only, "CSV only: no summary on stderr");
}

int run_sim(const SimOptions& opt) {
    config::ModelSettings ms;
    if (!opt.config.empty()) ms = config::load_model_settings(opt.config);
    auto& smc = ms.controllers.paper_smc;
    if (opt.E) smc.E = *opt.E;
    if (opt.a) smc.a = *opt.a;
    if (opt.hhat) smc.hhat_s = *opt.hhat;

    const Step st = parse_step(opt.step);
    if (st.from_bar < 0.0 || st.to_bar < 0.0 || st.from_bar > 10.0 || st.to_bar > 10.0)
        throw CLI::ValidationError("--step", "pressures must be between 0 and 10 bar");
    const bool open_loop = opt.hold_deg || opt.voltage_v || !opt.pulses.empty();
    std::vector<Pulse> pulses;
    for (const auto& p : opt.pulses)
        pulses.push_back(parse_pulse(p));
    const double dt = 0.001;

    std::unique_ptr<model::Plant> plant;
    if (opt.plant == "full") {
        auto full = std::make_unique<model::EvaluationModel>(ms.plant);
        ms.controllers.oracle_plant = full.get();  // the oracle reads the plant it runs on
        plant = std::move(full);
    } else {
        if (opt.controller == "oracle" && !open_loop)
            throw CLI::ValidationError("--controller",
                                       "the oracle reads the evaluation model's valve; use it "
                                       "with --plant full");
        plant = std::make_unique<model::ReducedModel>(smc.design, dt);
    }
    if (opt.nozzles >= 0) plant->set_nozzles_open(opt.nozzles);

    double start_deg = plant->steady_angle_deg(st.from_bar * kPa);
    if (opt.hold_deg) start_deg = *opt.hold_deg;
    if (opt.initial_deg) start_deg = *opt.initial_deg;
    plant->reset_steady(start_deg);

    std::unique_ptr<control::Controller> ctl;
    if (!open_loop) {
        ctl = control::make_controller(opt.controller, ms.controllers, dt);
        ctl->reset(plant->measured_pressure_pa());
    }

    sim::Profile prof;
    prof.dt_s = dt;
    prof.duration_s = opt.duration_s;
    prof.setpoint_pa = [st](double t) { return (t < 1.0 ? st.from_bar : st.to_bar) * kPa; };
    const double v = opt.voltage_v.value_or(0.0);
    prof.voltage_v = [v](double t) { return t < 1.0 ? 0.0 : v; };
    if (!pulses.empty())
        prof.voltage_v = [pulses](double t) {
            double start = 1.0;
            for (const auto& p : pulses) {
                if (t >= start && t < start + p.duration_s) return p.voltage_v;
                start += p.duration_s;
            }
            return 0.0;
        };
    if (open_loop)
        prof.setpoint_pa = [](double) { return std::numeric_limits<double>::quiet_NaN(); };

    sim::Trace tr;
    long k = 0;
    std::printf("t,setpoint_bar,pressure_bar,valve_deg,voltage_v\n");
    sim::run(*plant, ctl.get(), prof, [&](const sim::Sample& s) {
        tr.t_s.push_back(s.t_s);
        tr.pressure_pa.push_back(s.pressure_pa);
        if (k++ % opt.every_ms == 0) {
            if (std::isnan(s.setpoint_pa))
                std::printf("%.3f,,%.5f,%.4f,%.3f\n", s.t_s, s.pressure_pa / kPa, s.valve_deg,
                            s.voltage_v);
            else
                std::printf("%.3f,%.4f,%.5f,%.4f,%.3f\n", s.t_s, s.setpoint_pa / kPa,
                            s.pressure_pa / kPa, s.valve_deg, s.voltage_v);
        }
    });

    if (!opt.csv_only) {
        const double t_end = opt.duration_s;
        const double last = sim::mean_pressure(tr, std::max(0.0, t_end - 0.5), t_end);
        if (open_loop) {
            std::fprintf(stderr,
                         "open loop on the %s model: mean pressure over the last 0.5 s %.4f bar\n",
                         opt.plant.c_str(), last / kPa);
            if (!pulses.empty()) {
                const auto ts = sim::settle_time(tr, 1.0, st.to_bar * kPa);
                if (ts)
                    std::fprintf(stderr,
                                 "the pulses settle at %.3g bar (+-2 %%, 50 ms mean) %.3f s after "
                                 "t = 1 s; valve at rest at %.3f deg\n",
                                 st.to_bar, *ts - 1.0, plant->valve_deg());
                else
                    std::fprintf(stderr, "the pulses do not settle at %.3g bar by t = %.3g s\n",
                                 st.to_bar, t_end);
            }
        } else {
            const auto ts = sim::settle_time(tr, 1.0, st.to_bar * kPa);
            std::fprintf(stderr, "%s on the %s model, %.3g -> %.3g bar at t = 1 s: ",
                         std::string(ctl->name()).c_str(), opt.plant.c_str(), st.from_bar,
                         st.to_bar);
            if (ts)
                std::fprintf(stderr, "settled (+-2 %%, 50 ms mean) %.3f s after the step; ",
                             *ts - 1.0);
            else
                std::fprintf(stderr, "did not settle within +-2 %% by t = %.3g s; ", t_end);
            std::fprintf(stderr, "overshoot %.1f %%; last 0.5 s mean %.4f bar (error %+.2f %%)\n",
                         sim::overshoot_pct(tr, 1.0, st.from_bar * kPa, st.to_bar * kPa),
                         last / kPa, 100.0 * (last / (st.to_bar * kPa) - 1.0));
        }
    }
    return 0;
}

}  // namespace sprayd::bench

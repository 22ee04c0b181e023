// spraybench: benchmarks of sprayd's control quality, simulation and system figures.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "calibrate_command.hpp"
#include "config/toml_reader.hpp"
#include "control_command.hpp"
#include "history_command.hpp"
#include "micro.hpp"
#include "record_command.hpp"
#include "rt_command.hpp"
#include "sim_command.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
    // `micro` hands everything after it to Google Benchmark (--benchmark_filter=... etc.).
    if (argc >= 2 && std::string(argv[1]) == "micro") {
        std::vector<char*> args{argv[0]};
        for (int i = 2; i < argc; ++i)
            args.push_back(argv[i]);
        int n = static_cast<int>(args.size());
        return sprayd::bench::run_micro(n, args.data());
    }

    CLI::App app{"spraybench: control quality, simulation speed and system benchmarks of sprayd"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "spraybench " + std::string(sprayd::release()));
    sprayd::bench::SimOptions sim;
    sprayd::bench::add_sim_command(app, sim);
    sprayd::bench::ControlOptions control;
    sprayd::bench::add_control_command(app, control);
    sprayd::bench::RtOptions rt;
    sprayd::bench::add_rt_command(app, rt);
    sprayd::bench::CalibrateBenchOptions calibrate;
    sprayd::bench::add_calibrate_bench(app, calibrate);
    sprayd::bench::HistoryOptions history;
    sprayd::bench::add_history_command(app, history);
    sprayd::bench::RecordOptions record;
    sprayd::bench::add_record_command(app, record);
    app.add_subcommand("micro",
                       "Google Benchmark micro figures: simulator real-time factor, controller "
                       "step cost (options after it go to Google Benchmark, e.g. "
                       "--benchmark_filter=Smc)");
    try {
        app.parse(argc, argv);
        if (app.got_subcommand("sim")) return sprayd::bench::run_sim(sim);
        if (app.got_subcommand("control")) return sprayd::bench::run_control(control);
        if (app.got_subcommand("rt")) return sprayd::bench::run_rt(rt, argv[0]);
        if (app.got_subcommand("history")) return sprayd::bench::run_history(history);
        if (app.got_subcommand("calibrate")) return sprayd::bench::run_calibrate_bench(calibrate);
        if (app.got_subcommand("record")) return sprayd::bench::run_record(record);
    } catch (const CLI::ParseError& e) {
        // CLI11's own codes (105...) are not sprayd's: a usage error is 2, as for sprayctl.
        return app.exit(e) == 0 ? 0 : 2;
    } catch (const sprayd::config::ConfigError& e) {
        std::fprintf(stderr, "spraybench: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "spraybench: %s\n", e.what());
        return 1;
    }
    return 0;
}

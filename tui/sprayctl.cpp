// sprayctl: the scripting interface to sprayd, and its offline tools.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "analyze_command.hpp"
#include "calibrate_command.hpp"
#include "control_commands.hpp"
#include "history_commands.hpp"

int main(int argc, char** argv) {
    CLI::App app{
        "sprayctl: control and inspect sprayd from scripts; offline analysis tools.\n"
        "Exit status: 0 done, 1 refused by the daemon (its message on stderr), 2 usage "
        "error or no connection."};
    app.require_subcommand(1);
    sprayd::tui::AnalyzeOptions analyze;
    sprayd::tui::add_analyze_command(app, analyze);
    sprayd::tui::ControlOptions control;
    sprayd::tui::add_control_commands(app, control);
    sprayd::tui::HistoryOptions hist;
    sprayd::tui::add_history_commands(app, hist);
    sprayd::tui::CalibrateOptions calibrate;
    sprayd::tui::add_calibrate_command(app, calibrate);
    try {
        app.parse(argc, argv);
        if (app.got_subcommand("analyze")) return sprayd::tui::run_analyze(analyze);
        if (app.got_subcommand("calibrate"))
            return sprayd::tui::run_calibrate(calibrate, control.socket, control.json);
        if (sprayd::tui::is_history_command(app))
            return sprayd::tui::run_history(app, hist, control.socket, control.json);
        return sprayd::tui::run_control(app, control);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? 0 : 2;
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 1;
    }
}

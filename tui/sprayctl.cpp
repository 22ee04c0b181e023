// sprayctl: the scripting interface to sprayd, and its offline tools.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "analyze_command.hpp"

int main(int argc, char** argv) {
    CLI::App app{"sprayctl: control and inspect sprayd from scripts; offline analysis tools"};
    app.require_subcommand(1);
    sprayd::tui::AnalyzeOptions analyze;
    sprayd::tui::add_analyze_command(app, analyze);
    try {
        app.parse(argc, argv);
        if (app.got_subcommand("analyze")) return sprayd::tui::run_analyze(analyze);
    } catch (const CLI::ParseError& e) {
        return app.exit(e);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 1;
    }
    return 0;
}

// sprayctl: the scripting interface to sprayd, and its offline tools.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <algorithm>
#include <exception>

#include <string>
#include <vector>

#include "analyze_command.hpp"
#include "calibrate_command.hpp"
#include "control_commands.hpp"
#include "history_commands.hpp"
#include "version.hpp"
#include "wording.hpp"

namespace {

// The first word that is not an option (nor --socket's value): the command the user meant.
std::string first_word(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--socket") {
            ++i;
            continue;
        }
        if (!a.empty() && a[0] != '-') return a;
    }
    return "";
}

// A usage error: CLI11's message, and for an unknown command the nearest known one.
int usage_error(CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
    std::vector<std::string> names;
    for (const auto* sub : app.get_subcommands({}))
        names.push_back(sub->get_name());
    const std::string word = first_word(argc, argv);
    const bool known = word.empty() || std::find(names.begin(), names.end(), word) != names.end();
    if (!known) {
        const std::string near = sprayd::tui::nearest(word, names);
        const std::string hint =
            near.empty() ? std::string() : "; did you mean \"" + near + "\"?";
        std::fprintf(stderr, "sprayctl: \"%s\" is not a command%s (`sprayctl --help` lists them)\n",
                     word.c_str(), hint.c_str());
        return 2;
    }
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "sprayctl: control and inspect sprayd from scripts; offline analysis tools.\n"
        "Exit status: 0 done, 1 refused by the daemon (its message on stderr), 2 usage "
        "error or no connection."};
    app.require_subcommand(1);
    app.set_version_flag("--version", "sprayctl " + std::string(sprayd::release()));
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
        return usage_error(app, e, argc, argv);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "sprayctl: %s\n", e.what());
        return 1;
    }
}

// spraytop: the operator's dashboard for sprayd, in the terminal.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <string>

#include "app.hpp"
#include "units.hpp"
#include "version.hpp"

int main(int argc, char** argv) {
    CLI::App app{
        "spraytop: the operator's dashboard for sprayd. Shows the pressure, its set-point and "
        "trace, speed, rate, sections, gains and alarms; changes the mode, set-point, rate, "
        "sections and gains from the keyboard (? shows the keys)."};
    sprayd::spraytop::Options options;
    std::string units = "metric";
    app.add_option("--socket", options.socket,
                   "sprayd's control socket (default $SPRAYD_SOCKET, then "
                   "/run/sprayd/sprayd.sock)");
    app.add_option("--units", units,
                   "metric (bar, km/h, L/ha), us (psi, mph, US gal/ac) or imperial (psi, mph, "
                   "UK gal/ac); the u key changes them")
        ->check(CLI::IsMember({"metric", "us", "imperial"}));
    app.set_version_flag("--version", "spraytop " + std::string(sprayd::release()));
    app.add_flag("--mono", options.monochrome,
                 "No colours (also when NO_COLOR is set or the terminal has none)");
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? 0 : 2;
    }
    options.units =
        sprayd::spraytop::parse_unit_system(units).value_or(sprayd::spraytop::UnitSystem::metric);
    if (!::isatty(STDIN_FILENO) || !::isatty(STDOUT_FILENO)) {
        std::fprintf(stderr,
                     "spraytop: needs a terminal on stdin and stdout; from a script use "
                     "`sprayctl status` or `sprayctl watch`\n");
        return 2;
    }
    try {
        return sprayd::spraytop::run(options);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "spraytop: %s\n", e.what());
        return 1;
    }
}

#include "rt_command.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "client.hpp"

extern char** environ;

namespace sprayd::bench {

using nlohmann::json;
using clk = std::chrono::steady_clock;

namespace {

struct Daemon {
    Daemon(const std::string& bin, const std::string& config, bool no_rt) {
        char tmpl[] = "/tmp/spraybench-XXXXXX";
        dir = ::mkdtemp(tmpl);
        socket = dir + "/sprayd.sock";
        std::vector<std::string> argv = {bin,    "--sim", "--socket",
                                         socket, "--db",  dir + "/history.db"};
        if (!config.empty()) argv.insert(argv.end(), {"--config", config});
        if (no_rt) argv.push_back("--no-rt");
        std::vector<char*> a;
        for (auto& s : argv)
            a.push_back(s.data());
        a.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        const std::string log = dir + "/sprayd.log";
        posix_spawn_file_actions_addopen(&fa, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (posix_spawn(&pid, bin.c_str(), &fa, nullptr, a.data(), environ) != 0)
            throw std::runtime_error("cannot start " + bin);
        posix_spawn_file_actions_destroy(&fa);
        for (int i = 0; i < 500 && !std::filesystem::exists(socket); ++i)
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ~Daemon() {
        ::kill(pid, SIGTERM);
        int st = 0;
        // Bounded: a daemon that does not stop on SIGTERM is reported, then killed.
        bool gone = false;
        for (int i = 0; i < 500 && !gone; ++i) {
            gone = ::waitpid(pid, &st, WNOHANG) == pid;
            if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        if (!gone) {
            std::fprintf(stderr,
                         "spraybench rt: sprayd (pid %d) did not stop within 5 s of SIGTERM; "
                         "its log:\n",
                         static_cast<int>(pid));
            std::ifstream log(dir + "/sprayd.log");
            std::fprintf(stderr, "%s\n",
                         std::string(std::istreambuf_iterator<char>(log), {}).c_str());
            ::kill(pid, SIGKILL);
            ::waitpid(pid, &st, 0);
        }
        std::error_code ec;
        std::filesystem::remove_all(dir, ec);
    }
    // utime + stime of the daemon in seconds.
    double cpu_s() const {
        std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
        std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::istringstream is(s.substr(s.rfind(')') + 2));
        std::string f;
        std::vector<std::string> fields;
        while (is >> f)
            fields.push_back(f);
        const double ticks = static_cast<double>(::sysconf(_SC_CLK_TCK));
        return (std::stod(fields.at(11)) + std::stod(fields.at(12))) / ticks;  // fields 14, 15
    }
    std::string dir, socket;
    pid_t pid = -1;
};

struct Phase {
    std::string name;
    json rt;
    double cpu_pct = 0;
    double cycles = 0;
    double frames_per_client = 0;
};

Phase run_phase(const RtOptions& o, const std::string& bin, int watchers, const char* name) {
    Daemon d(bin, o.config, o.no_rt);
    tui::Client ctl(d.socket);
    ctl.request({{"class", "set_section"}, {"section", "all"}, {"on", true}});
    ctl.request({{"class", "set_mode"}, {"mode", "pressure"}});
    ctl.request({{"class", "set_pressure"}, {"bar", 3.0}});
    // The control client watches too: `watchers` clients in all, the daemon's limit is 64.
    if (watchers > 0) ctl.request({{"class", "watch"}, {"hz", o.watch_hz}});
    std::vector<std::unique_ptr<tui::Client>> ws;
    for (int i = 0; i + 1 < watchers; ++i) {
        ws.push_back(std::make_unique<tui::Client>(d.socket));
        ws.back()->request({{"class", "watch"}, {"hz", o.watch_hz}});
    }
    // Every watching client is read, the control client too (a client that does not read its
    // stream is dropped by the daemon, as it should be).
    std::vector<tui::Client*> all;
    if (watchers > 0) all.push_back(&ctl);
    for (auto& w : ws)
        all.push_back(w.get());
    const json st0 = ctl.request({{"class", "status"}});
    std::atomic<bool> done{false};
    std::atomic<long> frames{0};
    std::vector<std::thread> readers;
    const int nall = static_cast<int>(all.size());
    const int nthreads = std::min<int>(nall, 4);
    for (int t = 0; t < nthreads; ++t)
        readers.emplace_back([&, t] {
            try {
                while (!done) {
                    for (int i = t; i < nall; i += nthreads)
                        while (auto m = all[static_cast<std::size_t>(i)]->next_message(0.0))
                            if ((*m)["class"] == "sample") ++frames;
                    std::this_thread::sleep_for(std::chrono::milliseconds(1));
                }
            } catch (const std::exception& e) {
                std::fprintf(stderr, "spraybench rt: a watcher lost its connection: %s\n",
                             e.what());
            }
        });
    const double cpu0 = d.cpu_s();
    const auto t0 = clk::now();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
    const double wall = std::chrono::duration<double>(clk::now() - t0).count();
    const double cpu1 = d.cpu_s();
    done = true;  // the readers let go of the clients before ctl is used here again
    for (auto& r : readers)
        r.join();
    const json st1 = ctl.request({{"class", "status"}});
    Phase p;
    p.name = name;
    p.rt = st1["rt"];
    p.rt["overruns"] = st1["rt"]["overruns"].get<double>() - st0["rt"]["overruns"].get<double>();
    p.cpu_pct = 100.0 * (cpu1 - cpu0) / wall;
    p.cycles = st1["rt"]["cycles"].get<double>() - st0["rt"]["cycles"].get<double>();
    p.frames_per_client = nall > 0 ? static_cast<double>(frames) / nall / wall : 0.0;
    return p;
}

}  // namespace

void add_rt_command(CLI::App& app, RtOptions& opt) {
    auto* s = app.add_subcommand("rt",
                                 "The real daemon on the simulated sprayer: wake-up latency and "
                                 "missed periods idle and with watching clients, CPU share, "
                                 "status round trip");
    s->add_option("--duration", opt.duration_s, "Seconds per phase")
        ->check(CLI::Range(0.2, 3600.0))
        ->capture_default_str();
    s->add_option("--watchers", opt.watchers, "Clients watching in the loaded phase")
        ->check(CLI::Range(0, 64))
        ->capture_default_str();
    s->add_option("--watch-hz", opt.watch_hz, "Their rate")
        ->check(CLI::Range(1.0, 100.0))
        ->capture_default_str();
    s->add_option("--status-requests", opt.status_requests, "Status round trips timed")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    s->add_flag("--no-rt", opt.no_rt, "Run the daemon without SCHED_FIFO/mlockall");
    s->add_option("--sprayd", opt.sprayd, "The daemon binary (default: next to spraybench)");
    s->add_option("--config", opt.config, "Configuration for the daemon")->check(CLI::ExistingFile);
    s->add_flag("--json", opt.json, "Print one JSON object");
}

int run_rt(const RtOptions& o, const char* argv0) {
    std::string bin = o.sprayd;
    if (bin.empty()) bin = (std::filesystem::path(argv0).parent_path() / "sprayd").string();
    if (!std::filesystem::exists(bin)) {
        std::fprintf(stderr, "spraybench rt: no sprayd at %s (give --sprayd PATH)\n", bin.c_str());
        return 2;
    }
    std::fprintf(stderr, "spraybench rt: idle phase, %.3g s ...\n", o.duration_s);
    const Phase idle = run_phase(o, bin, 0, "idle");
    std::fprintf(stderr, "spraybench rt: %d watchers at %g Hz, %.3g s ...\n", o.watchers,
                 o.watch_hz, o.duration_s);
    const Phase loaded = run_phase(o, bin, o.watchers, "watchers");

    // Status round trips on an otherwise idle daemon.
    std::vector<double> rtt;
    {
        Daemon d(bin, o.config, o.no_rt);
        tui::Client c(d.socket);
        for (int i = 0; i < o.status_requests; ++i) {
            const auto t0 = clk::now();
            c.request({{"class", "status"}});
            rtt.push_back(std::chrono::duration<double, std::micro>(clk::now() - t0).count());
        }
    }
    std::sort(rtt.begin(), rtt.end());
    auto pct = [&](double q) {
        return rtt[std::min(rtt.size() - 1,
                            static_cast<std::size_t>(q * static_cast<double>(rtt.size())))];
    };

    json out = {{"phases", json::array()},
                {"status_rtt_us",
                 {{"p50", pct(0.5)}, {"p99", pct(0.99)}, {"max", rtt.back()}, {"n", rtt.size()}}},
                {"realtime", !o.no_rt}};
    for (const Phase* p : {&idle, &loaded})
        out["phases"].push_back({{"phase", p->name},
                                 {"latency_us", p->rt["latency_us"]},
                                 {"overruns", p->rt["overruns"]},
                                 {"cycles", p->cycles},
                                 {"cpu_pct_of_one_core", p->cpu_pct},
                                 {"frames_per_client_per_s", p->frames_per_client}});
    if (o.json) {
        std::printf("%s\n", out.dump().c_str());
        return 0;
    }
    std::printf(
        "| phase | wake-up p50 | p99 | p99.9 | max | missed periods | CPU (one core) | frames/s "
        "per client |\n");
    std::printf("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
    for (const Phase* p : {&idle, &loaded}) {
        const json& l = p->rt["latency_us"];
        char frames[32] = "-";
        if (p->name != "idle") std::snprintf(frames, sizeof frames, "%.1f", p->frames_per_client);
        std::printf("| %s | %g us | %g us | %g us | %g us | %llu of %.0f | %.1f %% | %s |\n",
                    p->name == "idle" ? "idle"
                                      : (std::to_string(o.watchers) + " watchers at " +
                                         std::to_string(static_cast<int>(o.watch_hz)) + " Hz")
                                            .c_str(),
                    l["p50"].get<double>(), l["p99"].get<double>(), l["p999"].get<double>(),
                    l["max"].get<double>(),
                    static_cast<unsigned long long>(p->rt["overruns"].get<double>()), p->cycles,
                    p->cpu_pct, frames);
    }
    std::printf(
        "\nstatus round trip over %zu requests: p50 %.0f us, p99 %.0f us, max %.0f us (%s)\n",
        rtt.size(), pct(0.5), pct(0.99), rtt.back(),
        o.no_rt ? "no SCHED_FIFO" : "SCHED_FIFO where permitted");
    return 0;
}

}  // namespace sprayd::bench

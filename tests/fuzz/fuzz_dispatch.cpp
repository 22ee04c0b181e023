// The control socket's request parser and dispatcher as the daemon runs them: bytes from a
// client go through a real Session (framing, the 4 KiB line limit, back-pressure) over a real
// Unix socket pair, then the request table (dispatch and authorization) and its handlers,
// which push their commands to a real RtLoop stepped by hand (no thread: each input ends with
// periods of the loop, so the command queue empties as the running loop would empty it).
// The history is off, so `history` and `export` are checked up to the refusal that says so.
//
// The first byte of an input chooses the peer: even, a writer (root); odd, a read-only user.
// Every reply must be one JSON object on one line with a "class"; an error has a "code" and a
// "message"; a read-only peer never gets "ok" from a write request.
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <list>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "asio.hpp"
#include "calibrate/sequence.hpp"
#include "calibration.hpp"
#include "control/registry.hpp"
#include "daemon_config.hpp"
#include "export_service.hpp"
#include "history_bridge.hpp"
#include "intent.hpp"
#include "log.hpp"
#include "protocol/protocol.hpp"
#include "requests.hpp"
#include "rt_loop.hpp"
#include "session.hpp"
#include "sim_plant_io.hpp"
#include "telemetry.hpp"
#include "time_base.hpp"

namespace {
using nlohmann::json;
namespace asio = boost::asio;
namespace d = sprayd::daemon;
namespace control = sprayd::control;

struct Rig final : d::SessionHost {
    asio::io_context io;
    d::DaemonConfig cfg;
    sprayd::sim::Scenario scenario;
    d::SimPlantIo plant;
    control::Supervisor sup;
    std::vector<std::string> names;
    d::RtLoop rt;
    d::TimeBase clock;
    d::Intent intent;
    d::HistoryBridge history;
    d::Telemetry telemetry;
    d::ExportService exports;
    sprayd::calibrate::Sequence sequence;
    d::Calibration calibration;
    d::RequestContext ctx;
    std::shared_ptr<d::Session> session[2];
    int client_fd[2] = {-1, -1};

    Rig()
        : scenario(make_scenario(cfg)),
          plant(scenario, cfg.boom.sections, cfg.boom.nozzles_per_section, 2.0),
          sup(cfg.safety, cfg.regulation, cfg.boom.nozzle),
          rt(loop_options(), plant, sup, controllers(cfg, names), 0),
          history(cfg, nullptr, clock),
          telemetry(cfg, rt, clock, history, intent, names),
          exports(io, cfg, nullptr),
          sequence(cfg.calibrate, cfg.period_s),
          calibration(cfg, rt, history, intent),
          ctx{cfg,     rt,    intent, telemetry, history,
              exports, clock, [] { return std::size_t{2}; }, calibration} {
        rt.set_calibration(&sequence);
        intent.E = cfg.model.controllers.paper_smc.E;
        intent.a = cfg.model.controllers.paper_smc.a;
        intent.hhat_s = cfg.model.controllers.paper_smc.hhat_s;
        intent.ud = cfg.model.controllers.paper_smc.u_d();
        for (int k = 0; k < 2; ++k)
            open(k);
    }

    static sprayd::sim::Scenario make_scenario(const d::DaemonConfig& c) {
        sprayd::sim::Scenario s;
        s.plant = c.model.plant;
        return s;
    }
    static d::RtOptions loop_options() {
        d::RtOptions o;
        o.realtime = false;
        return o;
    }
    static std::vector<std::unique_ptr<control::Controller>> controllers(
        const d::DaemonConfig& c, std::vector<std::string>& names) {
        std::vector<std::unique_ptr<control::Controller>> all;
        for (auto n : control::controller_names()) {
            names.emplace_back(n);
            all.push_back(control::make_controller(n, c.model.controllers, c.period_s));
        }
        return all;
    }

    // Session k: 0 a writer (root), 1 a read-only user. Opened again after a drop.
    void open(int k) {
        if (client_fd[k] >= 0) ::close(client_fd[k]);
        int fds[2];
        if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK, 0, fds) != 0) std::abort();
        client_fd[k] = fds[1];
        d::Peer p;
        p.pid = ::getpid();
        p.uid = k == 0 ? 0 : 65534;
        p.user = k == 0 ? "root" : "nobody";
        p.writer = k == 0;
        session[k] = std::make_shared<d::Session>(
            *this, asio::local::stream_protocol::socket(io, asio::local::stream_protocol(), fds[0]),
            p);
        session[k]->start();
        run();
        (void)take(k);  // the banner
    }

    // Until the io context is idle and no session waits for the export service's thread.
    void run() {
        for (int spins = 0; spins < 100000; ++spins) {
            io.restart();
            const std::size_t ran = io.poll();
            const bool waiting = (session[0] && session[0]->held() && !session[0]->closed()) ||
                                 (session[1] && session[1]->held() && !session[1]->closed());
            if (ran == 0 && !waiting) return;
            if (ran == 0) std::this_thread::yield();
        }
        std::abort();  // a reply that never came
    }

    // The loop's periods and the watchers' frames, as the io thread's tick does them.
    void tick() {
        rt.step_once();
        telemetry.drain();
        std::list<std::shared_ptr<d::Session>> all;
        for (const auto& s : session)
            if (s && !s->closed()) all.push_back(s);
        telemetry.fan_out(all, std::chrono::steady_clock::now());
        run();
    }

    std::string take(int k) {
        std::string out;
        char buf[65536];
        for (;;) {
            const ssize_t n = ::recv(client_fd[k], buf, sizeof buf, 0);
            if (n <= 0) break;
            out.append(buf, static_cast<std::size_t>(n));
        }
        return out;
    }

    json banner(const d::Peer& p) const override { return d::banner(cfg, p); }
    json on_request(d::Session& s, const json& req) override { return d::dispatch(ctx, s, req); }
    void on_drained(d::Session& s) override { exports.pump(s); }
    void on_closed(d::Session*) override {}
    double slow_client_timeout_s() const override { return 5.0; }
};

Rig& rig() {
    // Messages are still built and escaped, but not written: libFuzzer's output stays its own.
    static const bool quiet = (sprayd::daemon::log::set_max_priority(2), true);
    (void)quiet;
    static Rig* r = new Rig();  // lives as long as the process: the loop is never destroyed mid-run
    return *r;
}

bool is_write(std::string_view cls) {
    for (const auto& spec : d::request_table())
        if (spec.name == cls) return spec.access == d::Access::write;
    return false;
}

void check_replies(const std::string& out, bool reader) {
    std::string_view rest(out);
    while (!rest.empty()) {
        const auto nl = rest.find('\n');
        if (nl == std::string_view::npos) std::abort();  // every reply ends its line
        const json m = json::parse(rest.substr(0, nl), nullptr, false);
        rest.remove_prefix(nl + 1);
        if (m.is_discarded() || !m.is_object() || !m.contains("class") || !m["class"].is_string())
            std::abort();
        if (m["class"] == "error" &&
            (!m.contains("code") || !m["code"].is_string() || !m.contains("message")))
            std::abort();
        if (reader && m.contains("ok") && is_write(m["class"].get<std::string>())) std::abort();
    }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    Rig& r = rig();
    const int k = data[0] & 1;
    std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
    if (r.session[k]->closed()) r.open(k);
    // A partial line stays for the next input, as a client's next write would continue it;
    // the newline ends it here so that each input is judged on its own replies.
    std::string bytes(text);
    bytes.push_back('\n');
    std::size_t sent = 0;
    while (sent < bytes.size()) {
        const ssize_t n =
            ::send(r.client_fd[k], bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
        if (n < 0 && errno != EAGAIN) break;
        if (n > 0) sent += static_cast<std::size_t>(n);
        r.run();
        r.tick();
        check_replies(r.take(k), k == 1);
        if (r.session[k]->closed()) break;
    }
    for (int i = 0; i < 3; ++i)
        r.tick();
    check_replies(r.take(k), k == 1);
    return 0;
}

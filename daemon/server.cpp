#include "server.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <filesystem>

#include "auth.hpp"
#include "config/settings.hpp"
#include "log.hpp"
#include "paths.hpp"
#include "protocol/protocol.hpp"

namespace sprayd::daemon {

namespace asio = boost::asio;
using local = asio::local::stream_protocol;
using nlohmann::json;
using protocol::Error;

namespace {
constexpr auto kTick = std::chrono::milliseconds(10);
constexpr std::size_t kMaxPending = 16;  // connections being identified at once

Intent initial_intent(const DaemonConfig& cfg, std::size_t active_controller) {
    Intent i;
    i.setpoint_bar = cfg.initial_setpoint_bar;
    i.rate_lha = cfg.initial_rate_lha;
    i.controller = active_controller;
    const auto& p = cfg.model.controllers.paper_smc;
    i.E = p.E;
    i.a = p.a;
    i.hhat_s = p.hhat_s;
    i.ud = p.u_d();
    return i;
}
}  // namespace

Server::Server(asio::io_context& io, const DaemonConfig& cfg, RtLoop& rt,
               std::vector<std::string> controller_names, std::size_t active_controller,
               history::Writer* hist)
    : io_(io),
      cfg_(cfg),
      acceptor_(io),
      timer_(io),
      control_gid_(lookup_group(cfg.control_group)),
      intent_(initial_intent(cfg, active_controller)),
      record_(cfg, hist, clock_),
      history_(cfg, hist, clock_),
      telemetry_(cfg, rt, clock_, history_, intent_, std::move(controller_names)),
      exports_(io, cfg, hist),
      lookups_(io, exports_.background(), control_gid_),
      calibration_(cfg, rt, history_, intent_),
      requests_{cfg, rt, intent_, telemetry_, history_, exports_, clock_,
                [this] { return sessions_.size(); }, calibration_} {}

void Server::set_position_source(std::unique_ptr<PositionSource> src) {
    record_.set_source(std::move(src));
    history_.set_record(&record_);
}

Server::~Server() {
    stop();
}

void Server::prepare_socket_dir() {
    // As the unit's RuntimeDirectory: everyone may enter and read, writes are decided per peer.
    const auto made = make_last_directory(cfg_.socket, 0755, "the control socket");
    if (!made) return;
    log::notice("made the directory " + *made + " for the control socket");
    if (control_gid_ != static_cast<gid_t>(-1))
        if (::chown(made->c_str(), static_cast<uid_t>(-1), control_gid_) != 0)
            log::warning("cannot give " + *made + " to group " + cfg_.control_group);
}

void Server::start() {
    namespace fs = std::filesystem;
    prepare_socket_dir();
    const fs::path path(cfg_.socket);
    if (cfg_.socket.size() >= sizeof(sockaddr_un::sun_path))
        throw std::runtime_error("socket path " + cfg_.socket + " is longer than " +
                                 std::to_string(sizeof(sockaddr_un::sun_path) - 1) + " bytes");
    if (fs::exists(fs::symlink_status(path))) {
        if (fs::symlink_status(path).type() != fs::file_type::socket)
            throw std::runtime_error(cfg_.socket + " exists and is not a socket; not touching it");
        // Another sprayd answering there? Then do not steal its socket.
        local::socket probe(io_);
        boost::system::error_code ec;
        probe.connect(local::endpoint(cfg_.socket), ec);
        if (!ec) throw std::runtime_error("another sprayd is already serving " + cfg_.socket);
        fs::remove(path);
    }
    acceptor_.open(local());
    acceptor_.bind(local::endpoint(cfg_.socket));
    bound_ = true;
    acceptor_.listen(protocol::kMaxClients);
    // Every local user may connect; what a peer may change is decided from its credentials.
    ::chmod(cfg_.socket.c_str(), 0666);
    if (control_gid_ == static_cast<gid_t>(-1))
        log::notice("control group \"" + cfg_.control_group +
                    "\" does not exist: only root may change settings");
    accept();
    next_tick_ = std::chrono::steady_clock::now();
    tick();
}

void Server::stop() {
    if (stopped_) return;
    stopped_ = true;
    *alive_ = false;
    alive_.reset();
    boost::system::error_code ec;
    timer_.cancel();
    acceptor_.close(ec);
    auto sessions = sessions_;  // close() edits the list
    for (auto& s : sessions)
        s->close();
    sessions_.clear();
    std::error_code fec;
    if (bound_) std::filesystem::remove(cfg_.socket, fec);  // only the socket this one made
}

void Server::accept() {
    accepting_ = true;
    acceptor_.async_accept([this](boost::system::error_code ec, local::socket sock) {
        accepting_ = false;
        if (ec) {
            if (ec != asio::error::operation_aborted && !stopped_) accept();
            return;
        }
        // The peer's name and groups come from NSS, off this thread (peer_lookup.hpp).
        auto held = std::make_shared<local::socket>(std::move(sock));
        ++pending_;
        lookups_.identify(held->native_handle(),
                          [this, held, alive = std::weak_ptr<bool>(alive_)](Peer p) {
                              if (alive.expired()) return;
                              identified(*held, std::move(p));
                          });
        if (pending_ < kMaxPending) accept();
    });
}

void Server::identified(local::socket& sock, Peer peer) {
    --pending_;
    if (stopped_) return;
    admit(std::move(sock), std::move(peer));
    if (!accepting_) accept();
}

// Why a new peer is turned away, or "" to let it in. The last kWriterRoom places are kept for
// root and the control group, and no user but root takes more than kMaxPerUser: a crowd of
// read-only connections never locks out the operator.
std::string Server::refusal(const Peer& p) const {
    std::size_t readers = 0, same_user = 0;
    for (const auto& s : sessions_) {
        readers += s->peer().writer ? 0u : 1u;
        same_user += s->peer().uid == p.uid ? 1u : 0u;
    }
    const auto max = static_cast<std::size_t>(protocol::kMaxClients);
    if (sessions_.size() >= max)
        return "too many clients (" + std::to_string(max) + "); try again later";
    if (!p.writer && readers >= max - static_cast<std::size_t>(protocol::kWriterRoom))
        return "too many read-only clients (" + std::to_string(max - static_cast<std::size_t>(protocol::kWriterRoom)) +
               "; the other " + std::to_string(protocol::kWriterRoom) +
               " places are kept for root and group " + cfg_.control_group + "); try again later";
    if (p.uid != 0 && same_user >= static_cast<std::size_t>(protocol::kMaxPerUser))
        return "user " + p.user + " already has " + std::to_string(protocol::kMaxPerUser) +
               " connections, the most one user may hold; close one and try again";
    return "";
}

void Server::admit(local::socket sock, Peer peer) {
    if (const std::string why = refusal(peer); !why.empty()) {
        const std::string msg = protocol::to_line(protocol::error(nullptr, Error::busy, why));
        boost::system::error_code wec;
        sock.non_blocking(true, wec);
        asio::write(sock, asio::buffer(msg), wec);  // a new socket's buffer takes it, or not
        sock.close(wec);
        return;
    }
    // A bounded kernel buffer per client: a client that stops reading is noticed soon.
    const int sndbuf = 32 * 1024;
    ::setsockopt(sock.native_handle(), SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
    auto s = std::make_shared<Session>(*this, std::move(sock), std::move(peer));
    sessions_.push_back(s);
    s->start();
}

json Server::banner(const Peer& p) const {
    return daemon::banner(cfg_, p);
}

json Server::on_request(Session& s, const json& req) {
    return dispatch(requests_, s, req);
}

void Server::on_drained(Session& s) {
    exports_.pump(s);
}

void Server::on_closed(Session* s) {
    sessions_.remove_if([s](const std::shared_ptr<Session>& p) { return p.get() == s; });
}

void Server::record_startup(const std::vector<std::string>& restored) {
    history_.record_startup(restored);
}

void Server::record_shutdown() {
    telemetry_.drain();  // the loop's last samples and events, so the record ends where it stopped
    history_.record_shutdown(telemetry_.latest().mode, telemetry_.latest().t_s);
}

void Server::record_reload(const ReloadResult& r) {
    std::string note = r.valid ? "" : r.problem;
    for (const auto& a : r.applied)
        note += (note.empty() ? "applied " : "; applied ") + a;
    for (const auto& k : r.restart)
        note += (note.empty() ? "needs a restart: " : "; needs a restart: ") + k;
    history_.record("config", "reload", std::nullopt, r.valid ? "reloaded" : "kept",
                    note.empty() ? std::nullopt : std::optional<std::string>(note.substr(0, 2000)),
                    telemetry_.latest().t_s);
}

// GPS or NTP setting the time after boot: recorded, and the times from here on follow it.
void Server::note_clock_step() {
    const double t = telemetry_.latest().t_s;
    const std::string before = clock_.iso(t);
    const auto step_ms = clock_.follow_system_clock();
    if (!step_ms) return;
    const std::string note = "the system clock stepped by " +
                             config::format_number(static_cast<double>(*step_ms) / 1000.0) + " s";
    log::notice(note + "; the history's times follow it");
    history_.record("clock", "sprayd", before, clock_.iso(t), note, t);
}

void Server::tick() {
    telemetry_.drain();
    const auto now = std::chrono::steady_clock::now();
    history_.check(now, telemetry_.latest().t_s);
    calibration_.poll(telemetry_.latest().t_s);
    if (now >= next_clock_check_) {
        next_clock_check_ = now + std::chrono::seconds(1);
        note_clock_step();
    }
    telemetry_.fan_out(sessions_, now);
    tick_sessions_.assign(sessions_.begin(), sessions_.end());  // closing edits the list
    for (const auto& s : tick_sessions_) {
        s->check_partial_line(now, cfg_.slow_client_timeout_s);
        exports_.end_if_stalled(*s, now, cfg_.slow_client_timeout_s);
    }
    tick_sessions_.clear();
    next_tick_ += kTick;
    if (next_tick_ < now) next_tick_ = now + kTick;
    timer_.expires_at(next_tick_);
    timer_.async_wait([this](boost::system::error_code ec) {
        if (!ec && !stopped_) tick();
    });
}

}  // namespace sprayd::daemon

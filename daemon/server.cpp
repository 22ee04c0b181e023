#include "server.hpp"

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>

#include "control/stability.hpp"
#include "history/export.hpp"
#include "history/schema.hpp"
#include "log.hpp"
#include "protocol/protocol.hpp"

namespace sprayd::daemon {

namespace asio = boost::asio;
using local = asio::local::stream_protocol;
using nlohmann::json;
using protocol::Error;

namespace {
constexpr std::size_t kFrameQueueBytes = 32 * 1024;  // beyond this, watch frames are dropped
constexpr std::size_t kHardQueueBytes = 256 * 1024;  // beyond this, the client is dropped
constexpr auto kTick = std::chrono::milliseconds(10);

// Rounds for display; dividing by the inverse step keeps 3.3 as 3.3 in the JSON.
double round_to(double v, double step) {
    return std::round(v / step) / std::round(1.0 / step);
}
}  // namespace

// An export in progress on one connection: its own read-only connection to the database and
// a cursor, read a chunk at a time as the client takes them.
struct ExportState {
    history::Db db;
    std::unique_ptr<history::Cursor> cursor;
    json id;
    std::int64_t rows = 0;
};
constexpr int kExportChunkRows = 500;

// One client connection.
class Session : public std::enable_shared_from_this<Session> {
  public:
    Session(Server& srv, local::socket sock) : srv_(srv), sock_(std::move(sock)) {}

    void start(gid_t control_gid) {
        peer_ = identify_peer(sock_.native_handle(), control_gid);
        send(protocol::to_line(srv_.banner(peer_)));
        read();
    }

    void send(const std::string& line) {
        if (closed_) return;
        if (out_bytes_ + line.size() > kHardQueueBytes) {
            // Not even replies are read: the connection goes, the daemon does not grow.
            ++srv_.mutable_stats().clients_dropped_slow;
            log::warning("dropping client " + peer_.user + " (pid " + std::to_string(peer_.pid) +
                         "): it does not read its replies");
            close();
            return;
        }
        out_.push_back(line);
        out_bytes_ += line.size();
        if (!writing_) write();
    }

    // A telemetry frame: dropped when the client is behind, and the client dropped when it
    // stays behind.
    void send_frame(const std::string& line, std::chrono::steady_clock::time_point now) {
        if (out_bytes_ > kFrameQueueBytes) {
            ++srv_.mutable_stats().frames_dropped;
            ++frames_dropped_;
            if (!dropping_) {
                dropping_ = true;
                dropping_since_ = now;
            } else if (std::chrono::duration<double>(now - dropping_since_).count() >
                       srv_.config().slow_client_timeout_s) {
                ++srv_.mutable_stats().clients_dropped_slow;
                log::warning("dropping client " + peer_.user + " (pid " +
                             std::to_string(peer_.pid) +
                             "): it has not read its watch stream for " +
                             config::format_number(srv_.config().slow_client_timeout_s) + " s");
                close();
            }
            return;
        }
        dropping_ = false;
        send(line);
    }

    void close() {
        if (closed_) return;
        closed_ = true;
        boost::system::error_code ec;
        sock_.shutdown(local::socket::shutdown_both, ec);
        sock_.close(ec);
        srv_.close_session(this);
    }

    const Peer& peer() const { return peer_; }
    double watch_hz = 0.0;
    long watch_left = -1;  // frames still to send; -1: no limit
    std::chrono::steady_clock::time_point next_frame{};
    json watch_id;
    std::unique_ptr<ExportState> exporting;

  private:
    void read() {
        auto self = shared_from_this();
        sock_.async_read_some(
            asio::buffer(rbuf_), [this, self](boost::system::error_code ec, std::size_t n) {
                if (ec || closed_) {
                    close();
                    return;
                }
                for (std::size_t i = 0; i < n && !closed_; ++i) {
                    const char c = rbuf_[i];
                    if (c == '\n') {
                        if (discarding_) {
                            send(protocol::to_line(protocol::error(
                                nullptr, Error::line_too_long,
                                "request longer than " + std::to_string(protocol::kMaxLineBytes) +
                                    " bytes; it was discarded")));
                            discarding_ = false;
                        } else {
                            line(line_);
                        }
                        line_.clear();
                    } else if (!discarding_) {
                        if (line_.size() >= protocol::kMaxLineBytes) {
                            discarding_ = true;
                            line_.clear();
                        } else {
                            line_.push_back(c);
                        }
                    }
                }
                if (!closed_) read();
            });
    }

    void line(const std::string& text) {
        if (text.find_first_not_of(" \t\r") == std::string::npos) return;  // blank line
        json req = json::parse(text, nullptr, false);
        json reply;
        if (req.is_discarded() || !req.is_object()) {
            reply = protocol::error(nullptr, Error::bad_json,
                                    "not a JSON object; every request is one object on one line, "
                                    "e.g. {\"class\":\"status\",\"id\":1}");
        } else {
            reply = srv_.handle(*this, req);
        }
        if (!reply.is_null()) send(protocol::to_line(reply));
    }

    void write() {
        if (out_.empty() || closed_) {
            writing_ = false;
            // An export goes on only when the client has taken the previous chunk: the daemon
            // holds one chunk per export, whatever its size.
            if (!closed_ && exporting) srv_.pump_export(*this);
            return;
        }
        writing_ = true;
        auto self = shared_from_this();
        asio::async_write(sock_, asio::buffer(out_.front()),
                          [this, self](boost::system::error_code ec, std::size_t) {
                              if (ec) {
                                  close();
                                  return;
                              }
                              out_bytes_ -= out_.front().size();
                              out_.pop_front();
                              write();
                          });
    }

    Server& srv_;
    local::socket sock_;
    Peer peer_;
    std::array<char, 4096> rbuf_{};
    std::string line_;
    bool discarding_ = false;
    std::deque<std::string> out_;
    std::size_t out_bytes_ = 0;
    bool writing_ = false;
    bool closed_ = false;
    bool dropping_ = false;
    std::chrono::steady_clock::time_point dropping_since_{};
    std::uint64_t frames_dropped_ = 0;
};

Server::Server(asio::io_context& io, const DaemonConfig& cfg, RtLoop& rt,
               std::vector<std::string> controller_names, std::size_t active_controller,
               history::Writer* hist)
    : io_(io),
      cfg_(cfg),
      rt_(rt),
      acceptor_(io),
      timer_(io),
      controller_names_(std::move(controller_names)),
      active_controller_(active_controller),
      control_gid_(lookup_group(cfg.control_group)),
      wall_start_(std::chrono::system_clock::now()),
      intent_controller_(active_controller),
      hist_(hist) {
    hist_every_ =
        static_cast<std::uint64_t>(std::lround(1.0 / (cfg.history.sample_hz * cfg.period_s)));
    if (hist_every_ == 0) hist_every_ = 1;
    if (hist_ != nullptr && hist_->restored().open_job) {
        const auto& j = *hist_->restored().open_job;
        job_ = Job{j.name, j.started_ms, j.area_ha, j.volume_l, 0, 0, false};
    }
    const auto& p = cfg.model.controllers.paper_smc;
    E_ = p.E;
    a_ = p.a;
    hhat_ = p.hhat_s;
    ud_ = p.u_d();
    latest_.setpoint_bar = cfg.initial_setpoint_bar;
    latest_.rate_lha = cfg.initial_rate_lha;
    intent_.setpoint_bar = cfg.initial_setpoint_bar;
    intent_.rate_lha = cfg.initial_rate_lha;
    latest_.controller = static_cast<std::uint8_t>(active_controller);
}

Server::~Server() {
    stop();
}

void Server::start() {
    namespace fs = std::filesystem;
    const fs::path path(cfg_.socket);
    if (path.has_parent_path() && !fs::exists(path.parent_path())) {
        std::error_code ec;
        fs::create_directories(path.parent_path(), ec);
        if (ec)
            throw std::runtime_error("cannot create " + path.parent_path().string() + ": " +
                                     ec.message());
        ::chmod(path.parent_path().c_str(), 0770);
        // Group sprayd may enter, as the unit's RuntimeDirectory would have it.
        if (control_gid_ != static_cast<gid_t>(-1))
            if (::chown(path.parent_path().c_str(), static_cast<uid_t>(-1), control_gid_) != 0)
                log::warning("cannot give " + path.parent_path().string() + " to group " +
                             cfg_.control_group);
    }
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
    // The directory's permissions are the lock (0770, group sprayd); the socket itself is open.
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
    acceptor_.async_accept([this](boost::system::error_code ec, local::socket sock) {
        if (ec) {
            if (ec != asio::error::operation_aborted && !stopped_) accept();
            return;
        }
        ++stats_.clients_total;
        if (sessions_.size() >= static_cast<std::size_t>(protocol::kMaxClients)) {
            ++stats_.clients_refused;
            const std::string msg = protocol::to_line(
                protocol::error(nullptr, Error::busy,
                                "too many clients (" + std::to_string(protocol::kMaxClients) +
                                    "); try again later"));
            boost::system::error_code wec;
            asio::write(sock, asio::buffer(msg), wec);
            sock.close(wec);
        } else {
            // A bounded kernel buffer per client: a client that stops reading is noticed soon.
            const int sndbuf = 32 * 1024;
            ::setsockopt(sock.native_handle(), SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
            auto s = std::make_shared<Session>(*this, std::move(sock));
            sessions_.push_back(s);
            s->start(control_gid_);
        }
        accept();
    });
}

void Server::close_session(Session* s) {
    sessions_.remove_if([s](const std::shared_ptr<Session>& p) { return p.get() == s; });
}

bool Server::push(const RtCommand& c) {
    return rt_.push_command(c);
}

std::string Server::iso_time(double loop_t_s) const {
    const auto tp = wall_start_ + std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                      std::chrono::duration<double>(loop_t_s));
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(tp.time_since_epoch()).count();
    const std::time_t secs = static_cast<std::time_t>(ms / 1000);
    std::tm tm{};
    gmtime_r(&secs, &tm);
    char buf[80];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<int>(ms % 1000));
    return buf;
}

json Server::banner(const Peer& p) const {
    return {{"class", "version"},
            {"release", "0.1.0"},
            {"proto_major", protocol::kProtoMajor},
            {"proto_minor", protocol::kProtoMinor},
            {"plant", cfg_.backend},
            {"user", p.user},
            {"writable", p.writer}};
}

json Server::alarms_json(std::uint32_t alarms) const {
    json a = json::array();
    for (std::size_t i = 0; i < control::kAlarmCount; ++i) {
        if (!(alarms & (1u << i))) continue;
        const auto al = static_cast<control::Alarm>(i);
        a.push_back({{"code", control::alarm_code(al)},
                     {"since", iso_time(alarm_since_[i])},
                     {"message", control::alarm_message(al)}});
    }
    for (const auto& sa : soft_)
        if (sa.active)
            a.push_back(
                {{"code", sa.code}, {"since", iso_time(sa.since_s)}, {"message", sa.message}});
    return a;
}

json Server::status_json() const {
    const RtSample& s = latest_;
    json sections = json::array();
    for (int i = 0; i < cfg_.boom.sections; ++i)
        sections.push_back(((s.sections_requested >> i) & 1u) != 0);
    const auto lat = rt_.latency().summary();
    const GainBound b = gain_bound(cfg_);
    json j = {
        {"class", "status"},
        {"time", iso_time(s.t_s)},
        {"uptime_s", round_to(s.t_s, 0.001)},
        {"mode", control::mode_name(s.mode)},
        {"regulating", s.regulating},
        {"pressure_bar", round_to(mean_pressure_pa() * 1e-5, 1e-4)},
        {"pressure_raw_bar", round_to(s.pressure_pa * 1e-5, 1e-4)},
        {"setpoint_bar",
         round_to((s.mode == control::Mode::rate ? s.setpoint_pa * 1e-5 : s.setpoint_bar), 1e-4)},
        {"pressure_setpoint_bar", s.setpoint_bar},
        {"target_rate_lha", s.rate_lha},
        {"actual_rate_lha", round_to(s.actual_rate_lha, 0.1)},
        {"area_ha", round_to(s.area_ha, 1e-4)},
        {"volume_l", round_to(s.volume_l, 0.01)},
        {"speed_filtered_kmh", round_to(s.speed_filtered_kmh, 1e-3)},
        {"speed_kmh", round_to(s.speed_kmh, 1e-3)},
        {"speed_source",
         s.speed_source == RtSample::kNoSpeedSource
             ? std::string("none")
             : std::string(speed::source_name(static_cast<speed::Source>(s.speed_source)))},
        {"controller", controller_names_.at(s.controller)},
        {"controllers", controller_names_},
        {"gains", {{"E", E_}, {"a", a_}, {"hhat", hhat_}, {"ud", ud_}}},
        {"gain_bound", {{"E_max", round_to(b.e_max, 1e-4)}, {"why", b.why}}},
        {"valve_deg_est", round_to(s.valve_deg_est, 1e-4)},
        {"voltage_v", round_to(s.voltage_v, 1e-3)},
        {"sections", sections},
        {"nozzles_open", s.nozzles_open},
        {"alarms", alarms_json(s.alarms)},
        {"plant", cfg_.backend},
        {"clients", sessions_.size()},
        {"rt",
         {{"period_us", static_cast<int>(std::lround(rt_.period_s() * 1e6))},
          {"cycles", s.cycle},
          {"overruns", rt_.overruns()},
          {"latency_us",
           {{"p50", lat.p50}, {"p99", lat.p99}, {"p999", lat.p999}, {"max", lat.max}}}}},
    };
    if (!std::isnan(s.valve_deg_true)) j["valve_deg_sim"] = round_to(s.valve_deg_true, 1e-4);
    if (s.mode == control::Mode::rate) j["target_rate_lha"] = s.rate_lha;
    if (hist_ != nullptr) {
        const auto h = hist_->status();
        json hj = {{"path", h.path},
                   {"ok", h.open && h.ok},
                   {"rows_written", h.rows_written},
                   {"rows_dropped", h.rows_dropped},
                   {"backlog", h.backlog},
                   {"sample_hz", cfg_.history.sample_hz}};
        if (!h.problem.empty()) hj["problem"] = h.problem;
        j["history"] = hj;
    }
    if (job_) {
        const double area = job_->base_area + (job_->have_ref ? s.area_ha - job_->ref_area : 0.0);
        const double vol =
            job_->base_volume + (job_->have_ref ? s.volume_l - job_->ref_volume : 0.0);
        j["job"] = {{"name", job_->name},
                    {"started", history::iso_ms(job_->started_ms)},
                    {"area_ha", round_to(area, 1e-4)},
                    {"volume_l", round_to(vol, 0.01)}};
    }
    return j;
}

double Server::mean_pressure_pa() const {
    if (recent_n_ == 0) return latest_.pressure_pa;
    double sum = 0.0;
    for (std::size_t i = 0; i < recent_n_; ++i)
        sum += recent_pa_[i];
    return sum / static_cast<double>(recent_n_);
}

json Server::sample_json() const {
    const RtSample& s = latest_;
    json alarms = json::array();
    for (std::size_t i = 0; i < control::kAlarmCount; ++i)
        if (s.alarms & (1u << i))
            alarms.push_back(control::alarm_code(static_cast<control::Alarm>(i)));
    for (const auto& sa : soft_)
        if (sa.active) alarms.push_back(sa.code);
    return {
        {"class", "sample"},
        {"t", round_to(s.t_s, 0.001)},
        {"mode", control::mode_name(s.mode)},
        {"pressure_bar", round_to(mean_pressure_pa() * 1e-5, 1e-4)},
        {"pressure_raw_bar", round_to(s.pressure_pa * 1e-5, 1e-4)},
        {"setpoint_bar",
         round_to((s.mode == control::Mode::rate ? s.setpoint_pa * 1e-5 : s.setpoint_bar), 1e-4)},
        {"speed_kmh", round_to(s.speed_kmh, 1e-3)},
        {"valve_deg_est", round_to(s.valve_deg_est, 1e-4)},
        {"voltage_v", round_to(s.voltage_v, 1e-3)},
        {"sections", s.sections_requested},
        {"alarms", alarms}};
}

std::string Server::systemd_status() const {
    char buf[160];
    const RtSample& s = latest_;
    std::snprintf(buf, sizeof buf, "mode %s, %.2f bar (set-point %.2f bar)%s",
                  std::string(control::mode_name(s.mode)).c_str(), mean_pressure_pa() * 1e-5,
                  s.mode == control::Mode::rate ? s.setpoint_pa * 1e-5 : s.setpoint_bar,
                  s.alarms ? ", ALARM" : "");
    return buf;
}

void Server::tick() {
    // Take what the loop produced: keep the newest period, pass the events on.
    rt_.drain_samples([this](const RtSample& s) {
        latest_ = s;
        have_sample_ = true;
        recent_pa_[recent_pos_] = s.pressure_pa;
        recent_pos_ = (recent_pos_ + 1) % recent_pa_.size();
        recent_n_ = std::min(recent_n_ + 1, recent_pa_.size());
        if (job_ && !job_->have_ref) {
            job_->ref_area = s.area_ha;
            job_->ref_volume = s.volume_l;
            job_->have_ref = true;
        }
        hist_p_sum_ += s.pressure_pa;
        ++hist_p_n_;
        // Stored on a time grid, not by period count: a missed period must not skip a sample.
        const double every_s = static_cast<double>(hist_every_) * cfg_.period_s;
        if (hist_ != nullptr && s.t_s + 1e-9 >= hist_next_t_s_) {
            hist_next_t_s_ = (std::floor(s.t_s / every_s + 1e-9) + 1.0) * every_s;
            // The pressure stored is the mean over the periods since the last stored sample:
            // the ripple is averaged, not aliased.
            history::SampleRow r;
            r.t_ms = wall_ms(s.t_s);
            r.pressure_bar = hist_p_sum_ / static_cast<double>(hist_p_n_) * 1e-5;
            r.setpoint_bar = s.mode == control::Mode::rate ? s.setpoint_pa * 1e-5 : s.setpoint_bar;
            r.speed_kmh = s.speed_kmh;
            r.valve_deg = s.valve_deg_est;
            r.voltage_v = s.voltage_v;
            r.mode = static_cast<int>(s.mode);
            r.sections = s.sections_requested;
            r.target_rate_lha = s.rate_lha;
            r.actual_rate_lha = s.actual_rate_lha;
            r.area_ha_total = s.area_ha;
            r.volume_l_total = s.volume_l;
            hist_rows_.push_back(r);
            hist_p_sum_ = 0.0;
            hist_p_n_ = 0;
        }
    });
    if (hist_ != nullptr && !hist_rows_.empty()) {
        hist_->add_samples(hist_rows_);
        hist_rows_.clear();
    }
    std::vector<json> events;
    rt_.drain_events([&](const RtEvent& e) {
        if (e.kind == RtEvent::Kind::speed_source_changed) {
            const std::string to =
                e.value == RtSample::kNoSpeedSource
                    ? std::string("none")
                    : std::string(speed::source_name(static_cast<speed::Source>(e.value)));
            log::notice("speed source is now " + to);
            events.push_back(
                {{"class", "speed_source"}, {"source", to}, {"time", iso_time(e.t_s)}});
            record("speed_source", "sprayd", speed_source_name_, to, std::nullopt, wall_ms(e.t_s));
            speed_source_name_ = to;
            return;
        }
        if (e.kind == RtEvent::Kind::sections_by_scenario) {
            if (e.value != intent_.sections)
                record("sections", "scenario", history::sections_label(intent_.sections),
                       history::sections_label(e.value), std::nullopt, wall_ms(e.t_s));
            intent_.sections = e.value;
            log::info("scenario switched sections to mask " + std::to_string(e.value));
            return;
        }
        const auto idx = static_cast<std::size_t>(e.alarm);
        const bool raised = e.kind == RtEvent::Kind::alarm_raised;
        if (raised) alarm_since_[idx] = e.t_s;
        const std::string code(control::alarm_code(e.alarm));
        if (raised)
            log::warning("alarm " + code + ": " + std::string(control::alarm_message(e.alarm)));
        else
            log::notice("alarm " + code + " cleared");
        if (hist_ != nullptr) {
            if (raised)
                hist_->alarm_raised(code, wall_ms(e.t_s),
                                    std::string(control::alarm_message(e.alarm)));
            else
                hist_->alarm_cleared(code, wall_ms(e.t_s));
        }
        record("alarm", "safety", std::nullopt, code + (raised ? " raised" : " cleared"),
               std::nullopt, wall_ms(e.t_s));
        events.push_back({{"class", "alarm"},
                          {"code", code},
                          {"state", raised ? "raised" : "cleared"},
                          {"time", iso_time(e.t_s)},
                          {"message", control::alarm_message(e.alarm)}});
    });
    const auto now = std::chrono::steady_clock::now();
    if (hist_ != nullptr && now >= next_hist_check_) {
        check_history();
        next_hist_check_ = now + std::chrono::milliseconds(250);
    }
    for (auto& ev : to_watchers_)
        events.push_back(std::move(ev));
    to_watchers_.clear();
    std::string frame;
    auto sessions = sessions_;  // sending may close a session
    for (auto& s : sessions) {
        if (s->watch_hz <= 0) continue;
        for (const auto& ev : events)
            s->send(protocol::to_line(ev));
        if (!have_sample_ || now < s->next_frame) continue;
        if (frame.empty()) frame = protocol::to_line(sample_json());
        s->next_frame += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(1.0 / s->watch_hz));
        if (s->next_frame < now) s->next_frame = now;
        s->send_frame(frame, now);
        if (s->watch_left > 0 && --s->watch_left == 0) s->watch_hz = 0;
    }
    next_tick_ += kTick;
    if (next_tick_ < now) next_tick_ = now + kTick;
    timer_.expires_at(next_tick_);
    timer_.async_wait([this](boost::system::error_code ec) {
        if (!ec && !stopped_) tick();
    });
}

namespace {
// Field helpers: each returns false after filling `err` with the reply to send.
bool need_number(const json& req, const char* key, double lo, double hi, const char* unit,
                 double& out, json& err, const json& id, const std::string& hint = "") {
    if (!req.contains(key)) {
        err =
            protocol::error(id, Error::missing_field,
                            std::string("\"") + key + "\" is required (a number in " + unit + ")");
        return false;
    }
    const json& v = req[key];
    if (!v.is_number()) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key + "\" must be a number in " + unit);
        return false;
    }
    out = v.get<double>();
    if (!std::isfinite(out) || out < lo || out > hi) {
        err = protocol::error(id, Error::out_of_range,
                              std::string(key) + " = " + config::format_number(out) + " " + unit +
                                  " is outside the allowed range " + config::format_number(lo) +
                                  " to " + config::format_number(hi) + " " + unit + hint);
        return false;
    }
    return true;
}

bool need_string(const json& req, const char* key, std::string& out, json& err, const json& id,
                 const std::string& allowed) {
    if (!req.contains(key)) {
        err = protocol::error(id, Error::missing_field,
                              std::string("\"") + key + "\" is required: one of " + allowed);
        return false;
    }
    if (!req[key].is_string()) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key + "\" must be one of " + allowed);
        return false;
    }
    out = req[key].get<std::string>();
    return true;
}
}  // namespace

json Server::handle(Session& s, const json& req) {
    const json id = req.contains("id") ? req["id"] : json(nullptr);
    if (!req.contains("class")) {
        return protocol::error(id, Error::missing_field,
                               "\"class\" is required: the request's name, e.g. \"status\"");
    }
    if (!req["class"].is_string())
        return protocol::error(id, Error::bad_value, "\"class\" must be a string");
    const std::string cls = req["class"].get<std::string>();
    static const char* kKnown =
        "status, version, watch, set_mode, set_pressure, set_rate, set_speed, set_section, jog, "
        "nudge, set_gains, set_controller, history, export, job";
    const bool known = cls == "status" || cls == "version" || cls == "watch" || cls == "set_mode" ||
                       cls == "set_pressure" || cls == "set_rate" || cls == "set_section" ||
                       cls == "set_speed" || cls == "jog" || cls == "nudge" || cls == "set_gains" ||
                       cls == "set_controller" || cls == "history" || cls == "export" ||
                       cls == "job";
    if (!known)
        return protocol::error(id, Error::unknown_command,
                               "unknown request \"" + cls + "\"; known: " + kKnown);
    auto with_id = [&](json j) {
        if (!id.is_null()) j["id"] = id;
        return j;
    };
    if (!protocol::is_read_only_command(cls) && !s.peer().writer)
        return protocol::error(id, Error::not_authorized,
                               "user " + s.peer().user + " may only read; \"" + cls +
                                   "\" needs root or membership of group " + cfg_.control_group);
    json err;
    Intent& cur = intent_;  // what the operator has asked for, not a 10 ms old sample

    if (cls == "status") return with_id(status_json());
    if (cls == "history") return history_request(req, id);
    if (cls == "export") return export_request(s, req, id);
    if (cls == "job") return job_request(s, req, id);
    if (cls == "version") return with_id(banner(s.peer()));
    if (cls == "watch") {
        double hz = 10.0;
        if (req.contains("hz") && !need_number(req, "hz", 0.0, 1e6, "Hz", hz, err, id)) return err;
        double count = -1.0;
        if (req.contains("count") &&
            !need_number(req, "count", 1.0, 1e12, "frames", count, err, id))
            return err;
        const double capped = std::min<double>(hz, protocol::kMaxWatchHz);
        s.watch_hz = capped;
        s.watch_left = count > 0 ? static_cast<long>(count) : -1;
        s.next_frame = std::chrono::steady_clock::now();
        json r = {{"class", "watch"}, {"enabled", capped > 0}, {"hz", capped}};
        if (hz > protocol::kMaxWatchHz)
            r["note"] = "capped at " + std::to_string(protocol::kMaxWatchHz) + " Hz";
        return with_id(r);
    }
    if (cls == "set_mode") {
        std::string m;
        if (!need_string(req, "mode", m, err, id, "off, manual, pressure, rate")) return err;
        const auto mode = control::parse_mode(m);
        if (!mode)
            return protocol::error(id, Error::bad_value,
                                   "mode \"" + m + "\" is not one of off, manual, pressure, rate");
        if (!push({RtCommand::Kind::set_mode, static_cast<std::uint32_t>(*mode), 0, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        record("mode", s.peer().user, std::string(control::mode_name(intent_.mode)), m);
        intent_.mode = *mode;  // a following request sees the mode it asked for
        log::info("mode " + m + " by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"mode", m}});
    }
    if (cls == "set_pressure") {
        double bar = 0;
        const auto& r = cfg_.regulation;
        if (!need_number(req, "bar", r.min_bar, r.max_bar, "bar", bar, err, id,
                         " (the nozzles' range: regulation.min_bar to regulation.max_bar)"))
            return err;
        if (!push({RtCommand::Kind::set_pressure, 0, bar, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        record("setpoint", s.peer().user, config::format_number(intent_.setpoint_bar),
               config::format_number(bar));
        remember("setpoint_bar", config::format_number(bar));
        intent_.setpoint_bar = bar;
        log::info("pressure set-point " + config::format_number(bar) + " bar by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"setpoint_bar", bar}});
    }
    if (cls == "set_rate") {
        double lha = 0;
        if (!need_number(req, "lha", 1.0, 2000.0, "L/ha", lha, err, id)) return err;
        if (!push({RtCommand::Kind::set_rate, 0, lha, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        record("rate", s.peer().user, config::format_number(intent_.rate_lha),
               config::format_number(lha));
        remember("rate_lha", config::format_number(lha));
        intent_.rate_lha = lha;
        log::info("target rate " + config::format_number(lha) + " L/ha by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"target_rate_lha", lha}});
    }
    if (cls == "set_speed") {
        double kmh = 0;
        if (!need_number(req, "kmh", 0.0, 60.0, "km/h", kmh, err, id)) return err;
        if (!push({RtCommand::Kind::set_speed, 0, kmh, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        record("speed", s.peer().user, std::nullopt, config::format_number(kmh), "typed");
        log::info("typed speed " + config::format_number(kmh) + " km/h by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"speed_kmh", kmh}});
    }
    if (cls == "set_section") {
        std::uint32_t mask = cur.sections;
        const std::uint32_t all =
            cfg_.boom.sections >= 32 ? ~0u : ((1u << cfg_.boom.sections) - 1u);
        if (!req.contains("on"))
            return protocol::error(id, Error::missing_field, "\"on\" is required (true or false)");
        if (!req["on"].is_boolean())
            return protocol::error(id, Error::bad_value, "\"on\" must be true or false");
        const bool on = req["on"].get<bool>();
        if (req.contains("section") && req["section"].is_string() && req["section"] == "all") {
            mask = on ? all : 0u;
        } else {
            double n = 0;
            if (!need_number(req, "section", 1, cfg_.boom.sections, "(section number)", n, err, id))
                return err;
            if (n != std::floor(n))
                return protocol::error(id, Error::bad_value,
                                       "\"section\" must be a whole number or \"all\"");
            const std::uint32_t bit = 1u << (static_cast<int>(n) - 1);
            mask = on ? (mask | bit) : (mask & ~bit);
        }
        if (!push({RtCommand::Kind::set_sections, mask, 0, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        record("sections", s.peer().user, history::sections_label(intent_.sections),
               history::sections_label(mask));
        intent_.sections = mask;  // a following request builds on it
        json sec = json::array();
        for (int i = 0; i < cfg_.boom.sections; ++i)
            sec.push_back(((mask >> i) & 1u) != 0);
        log::info("sections " + sec.dump() + " by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"sections", sec}});
    }
    if (cls == "jog") {
        std::string dir;
        if (!need_string(req, "direction", dir, err, id, "open, close")) return err;
        if (dir != "open" && dir != "close")
            return protocol::error(id, Error::bad_value,
                                   "direction \"" + dir + "\" is not open or close");
        double ms = 0;
        if (!need_number(req, "ms", 1.0, 5000.0, "ms", ms, err, id)) return err;
        if (cur.mode != control::Mode::manual)
            return protocol::error(
                id, Error::wrong_mode,
                "jog needs manual mode; the mode is " + std::string(control::mode_name(cur.mode)));
        if (!push({RtCommand::Kind::jog, dir == "close" ? 1u : 0u, ms, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        log::info("jog " + dir + " " + config::format_number(ms) + " ms by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"direction", dir}, {"ms", ms}});
    }
    if (cls == "nudge") {
        std::string dir;
        if (!need_string(req, "direction", dir, err, id, "up, down")) return err;
        if (dir != "up" && dir != "down")
            return protocol::error(id, Error::bad_value,
                                   "direction \"" + dir + "\" is not up or down");
        const double k = 1.0 + (dir == "up" ? 1.0 : -1.0) * cfg_.regulation.nudge_pct / 100.0;
        if (cur.mode == control::Mode::rate) {
            const double lha = std::clamp(round_to(cur.rate_lha * k, 0.1), 1.0, 2000.0);
            if (!push({RtCommand::Kind::set_rate, 0, lha, 0, 0}))
                return protocol::error(id, Error::busy, "the control loop is busy; try again");
            record("rate", s.peer().user, config::format_number(intent_.rate_lha),
                   config::format_number(lha), "nudge " + dir);
            remember("rate_lha", config::format_number(lha));
            intent_.rate_lha = lha;
            log::info("nudge " + dir + ": target rate " + config::format_number(lha) + " L/ha by " +
                      s.peer().user);
            return with_id({{"class", cls}, {"ok", true}, {"target_rate_lha", lha}});
        }
        if (cur.mode == control::Mode::pressure) {
            const auto& r = cfg_.regulation;
            const double bar =
                std::clamp(round_to(cur.setpoint_bar * k, 0.001), r.min_bar, r.max_bar);
            if (!push({RtCommand::Kind::set_pressure, 0, bar, 0, 0}))
                return protocol::error(id, Error::busy, "the control loop is busy; try again");
            record("setpoint", s.peer().user, config::format_number(intent_.setpoint_bar),
                   config::format_number(bar), "nudge " + dir);
            remember("setpoint_bar", config::format_number(bar));
            intent_.setpoint_bar = bar;
            log::info("nudge " + dir + ": pressure set-point " + config::format_number(bar) +
                      " bar by " + s.peer().user);
            return with_id({{"class", cls}, {"ok", true}, {"setpoint_bar", bar}});
        }
        return protocol::error(id, Error::wrong_mode,
                               "nudge needs pressure or rate mode; the mode is " +
                                   std::string(control::mode_name(cur.mode)));
    }
    if (cls == "set_gains") {
        double E = E_, a = a_, hhat = hhat_;
        if (req.contains("E") && !need_number(req, "E", 0.0, 1000.0, "1/s", E, err, id)) return err;
        if (req.contains("a") && !need_number(req, "a", 0.0, 1000.0, "1/s", a, err, id)) return err;
        if (req.contains("hhat") && !need_number(req, "hhat", 0.0, 1.0, "s", hhat, err, id))
            return err;
        if (!req.contains("E") && !req.contains("a") && !req.contains("hhat"))
            return protocol::error(id, Error::missing_field,
                                   "give at least one of \"E\", \"a\", \"hhat\"");
        bool force = false;
        if (req.contains("force")) {
            if (!req["force"].is_boolean())
                return protocol::error(id, Error::bad_value, "\"force\" must be true or false");
            force = req["force"].get<bool>();
        }
        const GainBound b = gain_bound(cfg_);
        const bool unstable = E >= b.e_max;
        if (unstable && !force)
            return protocol::error(id, Error::unstable_gains,
                                   "E = " + config::format_number(E) + " is not below " +
                                       config::format_number(b.e_max) + " (" + b.why +
                                       "); send \"force\":true to apply it anyway");
        if (!push({RtCommand::Kind::set_gains, 0, E, a, hhat}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        auto gains_text = [](double e, double aa, double h) {
            return "E=" + config::format_number(e) + " a=" + config::format_number(aa) +
                   " hhat=" + config::format_number(h);
        };
        record("gains", s.peer().user, gains_text(E_, a_, hhat_), gains_text(E, a, hhat),
               unstable
                   ? std::optional<std::string>("forced beyond the stability bound E_max = " +
                                                config::format_number(b.e_max) + " (" + b.why + ")")
                   : std::nullopt);
        remember("gains_E", config::format_number(E));
        remember("gains_a", config::format_number(a));
        remember("gains_hhat", config::format_number(hhat));
        E_ = E;
        a_ = a;
        hhat_ = hhat;
        std::string what = "gains E=" + config::format_number(E) +
                           " a=" + config::format_number(a) +
                           " hhat=" + config::format_number(hhat) + " by " + s.peer().user;
        if (unstable)
            log::warning(what + ", FORCED beyond the stability bound " +
                         config::format_number(b.e_max) + " (" + b.why + ")");
        else
            log::info(what);
        return with_id({{"class", cls},
                        {"ok", true},
                        {"forced", unstable},
                        {"gains", {{"E", E}, {"a", a}, {"hhat", hhat}, {"ud", ud_}}}});
    }
    if (cls == "set_controller") {
        std::string name;
        std::string list;
        for (const auto& n : controller_names_)
            list += (list.empty() ? "" : ", ") + n;
        if (!need_string(req, "name", name, err, id, list)) return err;
        std::size_t idx = controller_names_.size();
        for (std::size_t i = 0; i < controller_names_.size(); ++i)
            if (controller_names_[i] == name) idx = i;
        if (idx == controller_names_.size())
            return protocol::error(id, Error::bad_value,
                                   "controller \"" + name + "\" is not one of " + list);
        const bool force =
            req.contains("force") && req["force"].is_boolean() && req["force"].get<bool>();
        const GainBound bound = gain_bound(cfg_);
        const bool unstable = name == "paper-smc" && E_ >= bound.e_max;
        if (unstable && !force)
            return protocol::error(id, Error::unstable_gains,
                                   "paper-smc's E = " + config::format_number(E_) +
                                       " is not below " + config::format_number(bound.e_max) +
                                       " (" + bound.why +
                                       "); send \"force\":true to run it anyway");
        if (unstable)
            log::warning("controller paper-smc FORCED with E = " + config::format_number(E_) +
                         " beyond the stability bound, by " + s.peer().user);
        if (!push({RtCommand::Kind::set_controller, static_cast<std::uint32_t>(idx), 0, 0, 0}))
            return protocol::error(id, Error::busy, "the control loop is busy; try again");
        record("controller", s.peer().user, controller_names_.at(intent_controller_), name,
               unstable ? std::optional<std::string>("forced beyond the stability bound")
                        : std::nullopt);
        remember("controller", name);
        intent_controller_ = idx;
        log::info("controller " + name + " by " + s.peer().user);
        return with_id({{"class", cls}, {"ok", true}, {"controller", name}});
    }
    return protocol::error(id, Error::unknown_command, "unknown request \"" + cls + "\"");
}

std::int64_t Server::wall_ms(double loop_t_s) const {
    const auto tp = wall_start_ + std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                      std::chrono::duration<double>(loop_t_s));
    return std::chrono::duration_cast<std::chrono::milliseconds>(tp.time_since_epoch()).count();
}

std::int64_t Server::now_ms() const {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
}

void Server::record(const std::string& kind, const std::string& actor,
                    std::optional<std::string> old_value, std::optional<std::string> new_value,
                    std::optional<std::string> note, std::optional<std::int64_t> t_ms) {
    const std::int64_t t = t_ms.value_or(now_ms());
    json j = {{"class", "event"}, {"time", history::iso_ms(t)}, {"kind", kind}, {"actor", actor}};
    if (old_value) j["old"] = *old_value;
    if (new_value) j["new"] = *new_value;
    if (note) j["note"] = *note;
    to_watchers_.push_back(std::move(j));
    if (hist_ != nullptr)
        hist_->add_event(
            {t, kind, actor, std::move(old_value), std::move(new_value), std::move(note)});
}

void Server::remember(const std::string& key, const std::string& value) {
    if (hist_ != nullptr) hist_->set_state(key, value, now_ms());
}

void Server::set_soft_alarm(std::size_t i, bool on, const std::string& message) {
    SoftAlarm& a = soft_[i];
    if (on) a.message = message;
    if (a.active == on) return;
    a.active = on;
    if (on) a.since_s = latest_.t_s;
    const std::int64_t t = wall_ms(latest_.t_s);
    if (on)
        log::warning(std::string("alarm ") + a.code + ": " + message);
    else
        log::notice(std::string("alarm ") + a.code + " cleared");
    to_watchers_.push_back({{"class", "alarm"},
                            {"code", a.code},
                            {"state", on ? "raised" : "cleared"},
                            {"time", history::iso_ms(t)},
                            {"message", a.message}});
    if (hist_ != nullptr) {
        if (on)
            hist_->alarm_raised(a.code, t, message);
        else
            hist_->alarm_cleared(a.code, t);
    }
}

void Server::check_history() {
    const auto h = hist_->status();
    const bool failing = !h.open || !h.ok;
    if (failing) {
        set_soft_alarm(0, true,
                       "History not being written (" + h.problem + "). Control goes on; " +
                           std::to_string(h.rows_dropped) + " rows lost so far, " +
                           std::to_string(h.backlog) + " waiting.");
    } else if (soft_[0].active) {
        log::notice("history: writing again; " + std::to_string(h.rows_dropped) +
                    " rows were lost in all");
        set_soft_alarm(0, false, "");
    }
    if (h.rows_dropped > hist_dropped_reported_ && !failing) {
        log::warning("history: " + std::to_string(h.rows_dropped - hist_dropped_reported_) +
                     " rows dropped");
        hist_dropped_reported_ = h.rows_dropped;
    }
    if (soft_[1].active && latest_.t_s > reset_alarm_until_s_) set_soft_alarm(1, false, "");
}

void Server::record_startup(const std::vector<std::string>& restored) {
    std::string note;
    for (const auto& r : restored)
        note += (note.empty() ? "restored " : ", ") + r;
    record("startup", "startup", std::nullopt, "sprayd 0.1.0",
           note.empty() ? std::nullopt : std::optional<std::string>(note));
    record("mode", "startup", std::nullopt, "off");
    if (hist_ == nullptr) return;
    const auto h = hist_->status();
    if (h.set_aside_as) {
        const std::string msg = "The history database was damaged; it was set aside as " +
                                *h.set_aside_as + " and a new one started.";
        record("history", "sprayd", std::nullopt, "new database", msg);
        reset_alarm_until_s_ = 600.0;  // shown for the first 10 minutes
        set_soft_alarm(1, true, msg);
    }
}

void Server::record_shutdown() {
    record("shutdown", "sprayd", std::string(control::mode_name(latest_.mode)),
           "valve holding, sections closed");
}

history::Db* Server::reader(std::string& why) {
    if (hist_ == nullptr) {
        why = "the history is off ([history] enabled = false)";
        return nullptr;
    }
    if (!reader_) {
        try {
            reader_ = std::make_unique<history::Db>(history::open_read_only(cfg_.database));
        } catch (const std::exception& e) {
            why = e.what();
            return nullptr;
        }
    }
    return reader_.get();
}

namespace {
// A time field: ISO 8601 UTC text or seconds since 1970.
bool need_time(const json& req, const char* key, std::int64_t& out, json& err, const json& id) {
    const json& v = req[key];
    std::optional<std::int64_t> t;
    if (v.is_number()) t = history::parse_time_ms(std::to_string(v.get<double>()));
    if (v.is_string()) t = history::parse_time_ms(v.get<std::string>());
    if (!t) {
        err = protocol::error(id, Error::bad_value,
                              std::string("\"") + key +
                                  "\" must be an ISO 8601 UTC time (2026-12-13T08:00:00Z) or "
                                  "seconds since 1970");
        return false;
    }
    out = *t;
    return true;
}
}  // namespace

json Server::history_request(const json& req, const json& id) {
    json err;
    double span = 600, points = 300, nevents = 20;
    if (req.contains("span_s") && !need_number(req, "span_s", 1, 86400, "s", span, err, id))
        return err;
    if (req.contains("points") && !need_number(req, "points", 10, 2000, "points", points, err, id))
        return err;
    if (req.contains("events") && !need_number(req, "events", 0, 200, "events", nevents, err, id))
        return err;
    std::string why;
    history::Db* db = reader(why);
    if (db == nullptr) return protocol::error(id, Error::no_history, "no history to read: " + why);
    const std::int64_t to = wall_ms(latest_.t_s);
    try {
        const auto series = history::recent_series(*db, to, static_cast<std::int64_t>(span * 1000),
                                                   static_cast<int>(points));
        json events = json::array();
        history::Stmt st(*db,
                         "SELECT t_ms, kind, actor, old, new, note FROM events ORDER BY id DESC "
                         "LIMIT ?1");
        st.bind(1, static_cast<std::int64_t>(nevents));
        while (st.step()) {
            json e = {{"time", history::iso_ms(st.int64(0))},
                      {"kind", std::string(st.text(1))},
                      {"actor", std::string(st.text(2))}};
            if (st.type(3) != SQLITE_NULL) e["old"] = std::string(st.text(3));
            if (st.type(4) != SQLITE_NULL) e["new"] = std::string(st.text(4));
            if (st.type(5) != SQLITE_NULL) e["note"] = std::string(st.text(5));
            events.push_back(std::move(e));
        }
        json r = {{"class", "history"},
                  {"to", history::iso_ms(to)},
                  {"every_s", series.every_s},
                  {"t", series.t},
                  {"pressure_bar", series.pressure_bar},
                  {"setpoint_bar", series.setpoint_bar},
                  {"events", events}};
        if (!id.is_null()) r["id"] = id;
        return r;
    } catch (const std::exception& e) {
        reader_.reset();  // open afresh next time
        return protocol::error(id, Error::no_history,
                               std::string("cannot read the history: ") + e.what());
    }
}

json Server::export_request(Session& s, const json& req, const json& id) {
    json err;
    std::string table;
    if (!need_string(req, "table", table, err, id, "samples, events, alarms, jobs")) return err;
    history::Query q;
    if (const auto t = history::parse_table(table))
        q.table = *t;
    else
        return protocol::error(
            id, Error::bad_value,
            "table \"" + table + "\" is not one of samples, events, alarms, jobs");
    if (req.contains("from") && !need_time(req, "from", q.from_ms, err, id)) return err;
    if (req.contains("to") && !need_time(req, "to", q.to_ms, err, id)) return err;
    if (req.contains("every_s")) {
        double every = 0;
        if (!need_number(req, "every_s", 0.001, 86400, "s", every, err, id)) return err;
        q.every_ms = std::llround(every * 1000.0);
    }
    if (s.exporting)
        return protocol::error(id, Error::busy, "an export is already running on this connection");
    std::string why;
    if (reader(why) == nullptr)
        return protocol::error(id, Error::no_history, "no history to export: " + why);
    try {
        auto e = std::make_unique<ExportState>();
        e->db = history::open_read_only(cfg_.database);
        e->cursor = std::make_unique<history::Cursor>(e->db, q);
        e->id = id;
        json names = json::array(), descriptions = json::array();
        for (const auto& c : e->cursor->columns()) {
            names.push_back(c.name);
            descriptions.push_back(c.description);
        }
        json r = {{"class", "export"},
                  {"table", table},
                  {"columns", names},
                  {"descriptions", descriptions},
                  {"source_rows", e->cursor->source_rows()}};
        if (!id.is_null()) r["id"] = id;
        s.exporting = std::move(e);
        return r;
    } catch (const std::invalid_argument& e) {
        return protocol::error(id, Error::bad_value, e.what());
    } catch (const std::exception& e) {
        return protocol::error(id, Error::no_history, std::string("cannot export: ") + e.what());
    }
}

void Server::pump_export(Session& s) {
    ExportState& e = *s.exporting;
    json rows = json::array();
    bool done = false;
    std::string error;
    try {
        json row;
        for (int i = 0; i < kExportChunkRows; ++i) {
            if (!e.cursor->next(row)) {
                done = true;
                break;
            }
            rows.push_back(std::move(row));
        }
    } catch (const std::exception& ex) {
        error = ex.what();
        done = true;
    }
    e.rows += static_cast<std::int64_t>(rows.size());
    const json id = e.id;
    const std::int64_t total = e.rows;
    if (done) s.exporting.reset();  // before sending: the send may drain and call back
    if (!rows.empty()) {
        json m = {{"class", "rows"}, {"rows", std::move(rows)}};
        if (!id.is_null()) m["id"] = id;
        s.send(protocol::to_line(m));
    }
    if (done) {
        json m = {{"class", "export_end"}, {"rows", total}};
        if (!id.is_null()) m["id"] = id;
        if (!error.empty()) m["error"] = error;
        s.send(protocol::to_line(m));
    }
}

json Server::job_request(Session& s, const json& req, const json& id) {
    json err;
    std::string action;
    if (!need_string(req, "action", action, err, id, "start, stop")) return err;
    const std::int64_t t = now_ms();
    auto summary = [&]() {
        const RtSample& x = latest_;
        const double area = job_->base_area + (job_->have_ref ? x.area_ha - job_->ref_area : 0.0);
        const double vol =
            job_->base_volume + (job_->have_ref ? x.volume_l - job_->ref_volume : 0.0);
        return json{{"name", job_->name},
                    {"started", history::iso_ms(job_->started_ms)},
                    {"area_ha", round_to(area, 1e-4)},
                    {"volume_l", round_to(vol, 0.01)}};
    };
    auto with_id = [&](json j) {
        if (!id.is_null()) j["id"] = id;
        return j;
    };
    if (action == "start") {
        std::string name = "job " + history::iso_ms(t).substr(0, 16);
        if (req.contains("name")) {
            if (!req["name"].is_string() || req["name"].get<std::string>().empty() ||
                req["name"].get<std::string>().size() > 100)
                return protocol::error(id, Error::bad_value,
                                       "\"name\" must be a text of 1 to 100 characters");
            name = req["name"].get<std::string>();
        }
        std::optional<std::string> before;
        if (job_) before = job_->name;
        job_ = Job{name, t, 0, 0, latest_.area_ha, latest_.volume_l, have_sample_};
        if (hist_ != nullptr) hist_->job_start(name, t);
        record("job", s.peer().user, before, name, "started");
        log::info("job \"" + name + "\" started by " + s.peer().user);
        return with_id({{"class", "job"}, {"ok", true}, {"job", summary()}});
    }
    if (action == "stop") {
        if (!job_) return protocol::error(id, Error::bad_value, "no job is running");
        const json sum = summary();
        if (hist_ != nullptr) hist_->job_stop(t);
        record("job", s.peer().user, job_->name, std::nullopt,
               "stopped: " + config::format_number(sum["area_ha"].get<double>()) + " ha, " +
                   config::format_number(sum["volume_l"].get<double>()) + " L");
        log::info("job \"" + job_->name + "\" stopped by " + s.peer().user);
        job_.reset();
        return with_id({{"class", "job"}, {"ok", true}, {"stopped", sum}});
    }
    return protocol::error(id, Error::bad_value, "action \"" + action + "\" is not start or stop");
}

}  // namespace sprayd::daemon

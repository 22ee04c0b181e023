// One client connection: framing (one JSON object per line, at most kMaxLineBytes) and
// back-pressure, in this one place. A client that does not read loses watch frames, and then
// its connection; the daemon never blocks on it and never grows for it.
#pragma once

#include <array>
#include <chrono>
#include <deque>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "asio.hpp"
#include "auth.hpp"

namespace sprayd::daemon {

class Session;
struct ExportJob;

/// What a session needs from the server that owns it.
class SessionHost {
  public:
    virtual nlohmann::json banner(const Peer& p) const = 0;
    /// The reply to one request (null: nothing to send now).
    virtual nlohmann::json on_request(Session& s, const nlohmann::json& req) = 0;
    /// The session's output has drained: an export may send its next chunk.
    virtual void on_drained(Session& s) = 0;
    virtual void on_closed(Session* s) = 0;
    /// How long a watcher may leave its stream unread before it is dropped.
    virtual double slow_client_timeout_s() const = 0;

  protected:
    ~SessionHost() = default;
};

/// A client's telemetry subscription.
struct Watch {
    double hz = 0.0;  // 0: not watching
    long left = -1;   // frames still to send; -1: no limit
    std::chrono::steady_clock::time_point next_frame{};
};

class Session : public std::enable_shared_from_this<Session> {
  public:
    using Socket = boost::asio::local::stream_protocol::socket;
    Session(SessionHost& host, Socket sock, Peer peer);
    ~Session();

    /// Sends the banner and starts reading.
    void start();
    /// A reply or an event: queued, and the client dropped if even these are not read.
    void send(const std::string& line);
    /// A telemetry frame: dropped when the client is behind, and the client dropped when it
    /// stays behind.
    void send_frame(const std::string& line, std::chrono::steady_clock::time_point now);
    void close();
    bool closed() const { return closed_; }
    /// A reply is being prepared elsewhere: no further request is taken until resume().
    void hold() { held_ = true; }
    bool held() const { return held_; }
    void resume();
    /// Closes the connection if it has held an unfinished request line for `timeout_s`.
    void check_partial_line(std::chrono::steady_clock::time_point now, double timeout_s);

    const Peer& peer() const { return peer_; }
    Watch watch;
    std::shared_ptr<ExportJob> exporting;

  private:
    void read();
    void take();
    void line(const std::string& text);
    void write();

    SessionHost& host_;
    Socket sock_;
    Peer peer_;
    std::array<char, 4096> rbuf_{};
    std::size_t rbuf_n_ = 0, rbuf_pos_ = 0;  // read, and taken so far
    bool paused_ = false;  // replies are waiting: the rest of rbuf_ waits, nothing more is read
    bool held_ = false;    // a reply is being prepared: the same
    std::string line_;
    bool discarding_ = false;
    std::chrono::steady_clock::time_point line_since_{};  // the first byte of the partial line
    std::deque<std::string> out_;
    std::size_t out_bytes_ = 0;
    bool writing_ = false;
    bool closed_ = false;
    bool dropping_ = false;
    std::chrono::steady_clock::time_point dropping_since_{};
};

}  // namespace sprayd::daemon

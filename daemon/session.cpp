#include "session.hpp"

#include <sys/socket.h>

#include <cerrno>

#include "config/settings.hpp"
#include "export_service.hpp"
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
// Read back-pressure: with this much output waiting, requests are taken no further until it
// drains to kResumeBytes. A client that sends many requests at once and reads its replies is
// then served at its own pace, never dropped.
constexpr std::size_t kPauseBytes = 64 * 1024;
constexpr std::size_t kResumeBytes = 16 * 1024;
}  // namespace

Session::Session(SessionHost& host, Socket sock, Peer peer)
    : host_(host), sock_(std::move(sock)), peer_(std::move(peer)) {}

Session::~Session() = default;

void Session::start() {
    send(protocol::to_line(host_.banner(peer_)));
    read();
}

void Session::send(const std::string& line) {
    if (closed_) return;
    if (!writing_ && out_.empty()) {
        // Nothing waits: the line goes straight into the socket's buffer, which takes it whole
        // almost always. No copy, no asynchronous operation: 64 watchers at 50 Hz cost the io
        // thread 3200 system calls a second and nothing more.
        const ssize_t n = ::send(sock_.native_handle(), line.data(), line.size(),
                                 MSG_DONTWAIT | MSG_NOSIGNAL);
        if (n == static_cast<ssize_t>(line.size())) {
            if (exporting) host_.on_drained(*this);
            return;
        }
        if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK) {
            close();
            return;
        }
        // The rest waits for the socket, in order, through the queue.
        const std::size_t sent = n > 0 ? static_cast<std::size_t>(n) : 0;
        out_.push_back(line.substr(sent));
        out_bytes_ += line.size() - sent;
        write();
        return;
    }
    if (out_bytes_ + line.size() > kHardQueueBytes) {
        // Not even replies are read: the connection goes, the daemon does not grow.
        log::warning("dropping client " + peer_.user + " (pid " + std::to_string(peer_.pid) +
                     "): it does not read its replies");
        close();
        return;
    }
    out_.push_back(line);
    out_bytes_ += line.size();
    if (!writing_) write();
}

void Session::send_frame(const std::string& line, std::chrono::steady_clock::time_point now) {
    if (out_bytes_ <= kFrameQueueBytes) {
        dropping_ = false;
        send(line);
        return;
    }
    if (!dropping_) {
        dropping_ = true;
        dropping_since_ = now;
    } else if (std::chrono::duration<double>(now - dropping_since_).count() >
               host_.slow_client_timeout_s()) {
        log::warning("dropping client " + peer_.user + " (pid " + std::to_string(peer_.pid) +
                     "): it has not read its watch stream for " +
                     config::format_number(host_.slow_client_timeout_s()) + " s");
        close();
    }
}

void Session::close() {
    if (closed_) return;
    closed_ = true;
    boost::system::error_code ec;
    sock_.shutdown(local::socket::shutdown_both, ec);
    sock_.close(ec);
    host_.on_closed(this);
}

void Session::read() {
    auto self = shared_from_this();
    sock_.async_read_some(asio::buffer(rbuf_),
                          [this, self](boost::system::error_code ec, std::size_t n) {
                              if (ec || closed_) {
                                  close();
                                  return;
                              }
                              rbuf_n_ = n;
                              rbuf_pos_ = 0;
                              take();
                          });
}

// Splits what was read into lines; a line over the limit is discarded up to its newline.
// Stops after a line whose replies filled the output (see kPauseBytes); write() resumes.
void Session::take() {
    while (rbuf_pos_ < rbuf_n_ && !closed_) {
        if (held_) return;
        const char c = rbuf_[rbuf_pos_++];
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
            if (out_bytes_ > kPauseBytes) {
                paused_ = true;
                return;
            }
            continue;
        }
        if (line_.empty() && !discarding_) line_since_ = std::chrono::steady_clock::now();
        if (discarding_) continue;
        if (line_.size() >= protocol::kMaxLineBytes) {
            discarding_ = true;
            line_.clear();
        } else {
            line_.push_back(c);
        }
    }
    if (!closed_ && !held_) read();
}

void Session::resume() {
    held_ = false;
    if (!paused_ && !closed_) take();
}

void Session::check_partial_line(std::chrono::steady_clock::time_point now, double timeout_s) {
    if (closed_ || paused_ || held_ || (line_.empty() && !discarding_)) return;
    if (std::chrono::duration<double>(now - line_since_).count() <= timeout_s) return;
    log::notice("closing client " + peer_.user + " (pid " + std::to_string(peer_.pid) +
                "): a request line unfinished for " + config::format_number(timeout_s) + " s");
    // Said once, without waiting: the connection goes whether or not the client reads it.
    const std::string msg = protocol::to_line(protocol::error(
        nullptr, Error::timeout,
        "a request line was left unfinished for " + config::format_number(timeout_s) +
            " s; the connection is closed. Send each request as one line ending in a newline"));
    if (out_.empty()) (void)::send(sock_.native_handle(), msg.data(), msg.size(),
                                   MSG_DONTWAIT | MSG_NOSIGNAL);
    close();
}

void Session::line(const std::string& text) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) return;  // blank line
    json req = json::parse(text, nullptr, false);
    json reply;
    if (req.is_discarded() || !req.is_object()) {
        reply = protocol::error(nullptr, Error::bad_json,
                                "not a JSON object; every request is one object on one line, "
                                "e.g. {\"class\":\"status\",\"id\":1}");
    } else {
        reply = host_.on_request(*this, req);
    }
    if (!reply.is_null()) send(protocol::to_line(reply));
}

void Session::write() {
    if (out_.empty() || closed_) {
        writing_ = false;
        // An export goes on only when the client has taken the previous chunk: the daemon
        // holds one chunk per export, whatever its size.
        if (!closed_ && exporting) host_.on_drained(*this);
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
                          if (paused_ && out_bytes_ <= kResumeBytes && !closed_) {
                              paused_ = false;
                              take();
                          }
                      });
}

}  // namespace sprayd::daemon

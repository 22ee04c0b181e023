#include "session.hpp"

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
}  // namespace

Session::Session(SessionHost& host, Socket sock) : host_(host), sock_(std::move(sock)) {}

Session::~Session() = default;

void Session::start(gid_t control_gid) {
    peer_ = identify_peer(sock_.native_handle(), control_gid);
    send(protocol::to_line(host_.banner(peer_)));
    read();
}

void Session::send(const std::string& line) {
    if (closed_) return;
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
                              take(n);
                              if (!closed_) read();
                          });
}

// Splits what was read into lines; a line over the limit is discarded up to its newline.
void Session::take(std::size_t n) {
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
                      });
}

}  // namespace sprayd::daemon

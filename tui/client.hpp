// A blocking client of sprayd's control socket (JSON lines), for sprayctl and spraytop.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

namespace sprayd::tui {

/// The socket to use: $SPRAYD_SOCKET, else /run/sprayd/sprayd.sock.
std::string default_socket();

class ConnectError : public std::runtime_error {
    using std::runtime_error::runtime_error;
};

class Client {
  public:
    /// Connects and reads the banner. Throws ConnectError with a message that says what to do.
    explicit Client(const std::string& socket_path, double timeout_s = 5.0);
    ~Client();
    Client(const Client&) = delete;
    Client& operator=(const Client&) = delete;

    const nlohmann::json& banner() const { return banner_; }
    bool writable() const { return banner_.value("writable", false); }

    /// Sends `req` with a fresh id and returns the reply with that id (an "error" class reply
    /// included). Lines of other classes that arrive meanwhile are queued for next_message().
    /// Throws ConnectError when the daemon goes away or does not answer in time.
    nlohmann::json request(nlohmann::json req);

    /// Sends `req` with a fresh id and returns that id at once; the reply arrives later through
    /// next_message(), for a client (spraytop) that must not wait. Throws ConnectError.
    long send_request(nlohmann::json req);

    /// The next message from the daemon (watch frames, alarms), or nullopt after `timeout_s`
    /// (0: only what has already arrived, without waiting).
    std::optional<nlohmann::json> next_message(double timeout_s);

    int fd() const { return fd_; }

  private:
    std::optional<std::string> read_line(double timeout_s);
    void send_line(const std::string& s);

    int fd_ = -1;
    double timeout_s_;
    std::string buf_;
    nlohmann::json banner_;
    std::vector<nlohmann::json> pending_;
    long next_id_ = 1;
};

}  // namespace sprayd::tui

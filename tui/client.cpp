#include "client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "protocol/protocol.hpp"

namespace sprayd::tui {

using nlohmann::json;

std::string default_socket() {
    if (const char* s = std::getenv("SPRAYD_SOCKET"); s && *s) return s;
    return protocol::kDefaultSocket;
}

Client::Client(const std::string& path, double timeout_s) : timeout_s_(timeout_s) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path) throw ConnectError("socket path too long: " + path);
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    fd_ = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw ConnectError(std::string("socket: ") + std::strerror(errno));
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        const int e = errno;
        ::close(fd_);
        fd_ = -1;
        std::string why = std::strerror(e), hint;
        struct stat st {};
        const bool exists = ::stat(path.c_str(), &st) == 0;
        if (exists && S_ISDIR(st.st_mode)) {
            why = "it is a directory, not sprayd's socket";
            hint = ": give the socket's own path (for example --socket " + path +
                   "/sprayd.sock), or set $SPRAYD_SOCKET to it";
        } else if (exists && !S_ISSOCK(st.st_mode)) {
            why = "it is a file, not sprayd's socket";
            hint = ": give the path sprayd serves (its --socket; by default " +
                   std::string(protocol::kDefaultSocket) + ")";
        } else if (e == ENOENT || e == ECONNREFUSED) {
            hint =
                " (is sprayd running? `systemctl status sprayd`, or set --socket / $SPRAYD_SOCKET)";
        } else if (e == EACCES) {
            hint = " (the socket directory admits root and group sprayd)";
        }
        throw ConnectError("cannot connect to " + path + ": " + why + hint);
    }
    auto line = read_line(timeout_s_);
    if (!line) throw ConnectError("sprayd at " + path + " sent no banner");
    banner_ = json::parse(*line, nullptr, false);
    if (banner_.is_discarded() || !banner_.is_object())
        throw ConnectError("sprayd at " + path + " sent a bad banner");
    if (banner_.value("class", "") == "error")
        throw ConnectError("sprayd refused the connection: " + banner_.value("message", ""));
}

Client::~Client() {
    if (fd_ >= 0) ::close(fd_);
}

void Client::send_line(const std::string& s) {
    std::size_t off = 0;
    while (off < s.size()) {
        const ssize_t n = ::send(fd_, s.data() + off, s.size() - off, MSG_NOSIGNAL);
        if (n < 0) {
            if (errno == EINTR) continue;
            throw ConnectError(std::string("lost the connection to sprayd: ") +
                               std::strerror(errno));
        }
        off += static_cast<std::size_t>(n);
    }
}

std::optional<std::string> Client::read_line(double timeout_s) {
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::duration_cast<clock::duration>(
                                             std::chrono::duration<double>(timeout_s));
    for (;;) {
        if (auto nl = buf_.find('\n'); nl != std::string::npos) {
            std::string line = buf_.substr(0, nl);
            buf_.erase(0, nl + 1);
            return line;
        }
        const auto left =
            std::chrono::duration_cast<std::chrono::milliseconds>(deadline - clock::now()).count();
        if (left < 0) return std::nullopt;  // 0: look once without waiting
        pollfd p{fd_, POLLIN, 0};
        const int r = ::poll(&p, 1, static_cast<int>(left));
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) return std::nullopt;
        char tmp[8192];
        const ssize_t n = ::recv(fd_, tmp, sizeof tmp, 0);
        if (n == 0) throw ConnectError("sprayd closed the connection");
        if (n < 0) {
            if (errno == EINTR || errno == EAGAIN) continue;
            throw ConnectError(std::string("lost the connection to sprayd: ") +
                               std::strerror(errno));
        }
        buf_.append(tmp, static_cast<std::size_t>(n));
    }
}

long Client::send_request(json req) {
    const long id = next_id_++;
    req["id"] = id;
    send_line(protocol::to_line(req));
    return id;
}

json Client::request(json req) {
    const long id = send_request(std::move(req));
    // One deadline for the reply, however many other lines (watch frames) come first.
    using clock = std::chrono::steady_clock;
    const auto deadline = clock::now() + std::chrono::duration_cast<clock::duration>(
                                             std::chrono::duration<double>(timeout_s_));
    for (;;) {
        const double left = std::chrono::duration<double>(deadline - clock::now()).count();
        auto line = left > 0.0 ? read_line(left) : std::nullopt;
        if (!line)
            throw ConnectError("sprayd did not answer within " +
                               std::to_string(static_cast<int>(timeout_s_)) + " s");
        json j = json::parse(*line, nullptr, false);
        if (j.is_discarded() || !j.is_object()) continue;
        if (j.contains("id") && j["id"] == id) return j;
        if (j.value("class", "") == "error" && !j.contains("id")) return j;
        pending_.push_back(std::move(j));
    }
}

std::optional<json> Client::next_message(double timeout_s) {
    if (!pending_.empty()) {
        json j = std::move(pending_.front());
        pending_.erase(pending_.begin());
        return j;
    }
    for (;;) {
        auto line = read_line(timeout_s);
        if (!line) return std::nullopt;
        json j = json::parse(*line, nullptr, false);
        if (!j.is_discarded() && j.is_object()) return j;
    }
}

}  // namespace sprayd::tui

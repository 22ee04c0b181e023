// A raw connection to the control socket, for what a well-behaved client would never send.
#pragma once

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

namespace sprayd::test {

struct Raw {
    explicit Raw(const std::string& path) {
        fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
        sockaddr_un a{};
        a.sun_family = AF_UNIX;
        std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
        ok = ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    }
    ~Raw() { ::close(fd); }
    Raw(const Raw&) = delete;
    Raw& operator=(const Raw&) = delete;
    void send(const std::string& s) const { (void)::send(fd, s.data(), s.size(), MSG_NOSIGNAL); }
    /// The next line, or "" after `timeout_ms` without one or at the end of the stream.
    std::string line(int timeout_ms = 3000) {
        for (;;) {
            if (auto nl = buf.find('\n'); nl != std::string::npos) {
                std::string l = buf.substr(0, nl);
                buf.erase(0, nl + 1);
                return l;
            }
            pollfd p{fd, POLLIN, 0};
            if (::poll(&p, 1, timeout_ms) <= 0) return "";
            char tmp[4096];
            const ssize_t n = ::recv(fd, tmp, sizeof tmp, 0);
            if (n <= 0) {
                eof = true;
                return "";
            }
            buf.append(tmp, static_cast<std::size_t>(n));
        }
    }
    nlohmann::json reply(const std::string& req) {
        send(req);
        return nlohmann::json::parse(line(), nullptr, false);
    }
    int fd;
    bool ok = false;
    bool eof = false;
    std::string buf;
};

}  // namespace sprayd::test

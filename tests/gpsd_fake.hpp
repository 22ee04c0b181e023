// A real gpsd for the tests, fed by gpsfake with an NMEA log the test writes: the sentences,
// a log of a receiver with a fix and then without one, and gpsfake in a process group of its
// own, killed at the end.
#pragma once

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <thread>

namespace sprayd::test {

// One NMEA sentence with its checksum.
inline std::string nmea(const std::string& body) {
    unsigned char sum = 0;
    for (char c : body)
        sum ^= static_cast<unsigned char>(c);
    char tail[8];
    std::snprintf(tail, sizeof tail, "*%02X\r\n", sum);
    return "$" + body + tail;
}

// `fixes` seconds of a receiver with a 3D fix moving east at `kmh`, then `lost` seconds
// without a fix. The speed in RMC is in knots. With `sky` it talks as a real one does: GSA (the
// satellites used and the DOPs, which gpsd reports in SKY: HDOP 0.9, 8 satellites) and GSV too.
inline std::string nmea_log(double kmh, int fixes, int lost, bool sky = false) {
    std::string out;
    for (int s = 0; s < fixes + lost; ++s) {
        char t[16], body[160];
        std::snprintf(t, sizeof t, "10%02d%02d.00", s / 60, s % 60);
        const bool fix = s < fixes;
        std::snprintf(body, sizeof body,
                      "GPGGA,%s,5050.0000,N,00440.0000,E,%d,%02d,0.9,20.0,M,47.0,M,,", t,
                      fix ? 1 : 0, fix ? 8 : 0);
        out += nmea(body);
        if (sky) {
            out += nmea(fix ? "GPGSA,A,3,01,02,03,04,05,06,07,08,,,,,1.8,0.9,1.5"
                            : "GPGSA,A,1,,,,,,,,,,,,,,,");
            out += nmea("GPGSV,2,1,08,01,40,083,46,02,17,308,41,03,07,344,39,04,22,228,45");
            out += nmea("GPGSV,2,2,08,05,40,083,46,06,17,308,41,07,07,344,39,08,22,228,45");
        }
        std::snprintf(body, sizeof body,
                      "GPRMC,%s,%c,5050.0000,N,00440.0000,E,%.3f,90.0,131226,,,%c", t,
                      fix ? 'A' : 'V', fix ? kmh / 1.852 : 0.0, fix ? 'A' : 'N');
        out += nmea(body);
    }
    return out;
}

inline int free_tcp_port() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(fd);
    return ntohs(a.sin_port);
}

// gpsfake (with the gpsd it starts) in a process group of its own, killed at the end.
class GpsFake {
  public:
    GpsFake(const std::string& dir, const std::string& log_text, double cycle_s, bool once,
            int port_number = 0)
        : port_(port_number > 0 ? port_number : free_tcp_port()) {
        const std::string log = dir + "/fix.nmea";
        std::ofstream(log) << log_text;
        const std::string out = dir + "/gpsfake.log";
        const std::string cycle = std::to_string(cycle_s);
        const std::string port = std::to_string(port_);
        pid_ = ::fork();
        if (pid_ == 0) {
            ::setpgid(0, 0);
            // The child's output to the log; a child that cannot open it ends (and a
            // fortified freopen must have its result used).
            if (std::freopen(out.c_str(), "w", stdout) == nullptr ||
                std::freopen(out.c_str(), "a", stderr) == nullptr)
                ::_exit(127);
            if (once)
                ::execlp("gpsfake", "gpsfake", "-q", "-n", "-1", "-c", cycle.c_str(), "-P",
                         port.c_str(), log.c_str(), nullptr);
            else
                ::execlp("gpsfake", "gpsfake", "-q", "-n", "-c", cycle.c_str(), "-P", port.c_str(),
                         log.c_str(), nullptr);
            std::_Exit(127);
        }
        ::setpgid(pid_, pid_);
        group_ = pid_;
    }
    ~GpsFake() { kill(); }
    void kill() {
        if (pid_ <= 0) return;
        ::kill(-pid_, SIGTERM);
        for (int i = 0; i < 40; ++i) {
            if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
                pid_ = -1;
                break;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        if (pid_ > 0) {
            ::kill(-pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
            pid_ = -1;
        }
        if (group_ > 1) ::kill(-group_, SIGKILL);  // gpsd, if it outlived gpsfake
        group_ = -1;
    }
    int port() const { return port_; }

  private:
    int port_;
    pid_t pid_ = -1;
    pid_t group_ = -1;
};

}  // namespace sprayd::test

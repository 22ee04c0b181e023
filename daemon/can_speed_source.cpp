#include "can_speed_source.hpp"

#include <fcntl.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "can/j1939.hpp"
#include "can_socket.hpp"

namespace sprayd::daemon {

namespace j = can::j1939;

std::uint32_t speed_pgn(const std::string& m) {
    if (m == "wheel") return j::kPgnWheelBasedSpeed;
    if (m == "ground") return j::kPgnGroundBasedSpeed;
    if (m == "machine_selected") return j::kPgnMachineSelectedSpeed;
    if (m == "ccvs") return j::kPgnCcvs;
    return 0;
}

int open_socketcan_speed(const CanSpeedConfig& c) {
    // The PGN sits in bits 8-25 of the identifier (PDU2: PF >= 240, so PS is part of it).
    can_filter f{};
    f.can_id = (speed_pgn(c.message) << 8) | CAN_EFF_FLAG;
    f.can_mask = (0x3FFFFu << 8) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    if (c.source_address >= 0) {
        f.can_id |= static_cast<canid_t>(c.source_address);
        f.can_mask |= 0xFFu;
    }
    return open_can_raw(c.interface, f);
}

CanSpeedSource::CanSpeedSource(int fd, const CanSpeedConfig& c)
    : fd_(fd), pgn_(speed_pgn(c.message)), sa_(c.source_address) {
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

CanSpeedSource::~CanSpeedSource() {
    if (fd_ >= 0) ::close(fd_);
}

void CanSpeedSource::poll(double t_s, speed::Reading& r) {
    can_frame f{};
    for (;;) {
        const ssize_t n = ::recv(fd_, &f, sizeof f, MSG_DONTWAIT);
        if (n < 0) break;
        if (static_cast<std::size_t>(n) != sizeof f || !(f.can_id & CAN_EFF_FLAG)) {
            ++ignored_;
            continue;
        }
        // The kernel filter already did this on a CAN socket; a test's socketpair has none.
        const j::Id id = j::parse_id(f.can_id & CAN_EFF_MASK);
        if (id.pgn != pgn_ || (sa_ >= 0 && id.source != sa_)) {
            ++ignored_;
            continue;
        }
        std::optional<double> kmh;
        if (pgn_ == j::kPgnCcvs) {
            const auto m = j::decode_ccvs(f);
            if (!m) {
                ++ignored_;
                continue;
            }
            kmh = j::forward_speed_kmh(*m);
        } else {
            const auto m = j::decode_speed_distance(f);
            if (!m) {
                ++ignored_;
                continue;
            }
            kmh = j::forward_speed_kmh(*m);
        }
        ++accepted_;
        // Reverse, error and not available arrive as readings that are not valid.
        r = {t_s, kmh.value_or(0.0), kmh.has_value()};
    }
}

}  // namespace sprayd::daemon

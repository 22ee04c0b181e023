#include "can_socket.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace sprayd::daemon {

int open_can_raw(const std::string& interface, const can_filter& filter) {
    return open_can_raw(interface, std::span<const can_filter>(&filter, 1));
}

int open_can_raw(const std::string& interface, std::span<const can_filter> filters) {
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) {
        const int e = errno;
        throw std::system_error(e, std::generic_category(),
                                "CAN interface " + interface + ": socket(PF_CAN)" +
                                    (e == EAFNOSUPPORT ? " (this kernel has no SocketCAN: "
                                                         "load the can and can_raw modules)"
                                                       : ""));
    }
    auto fail = [&](const std::string& what) {
        const int e = errno;
        ::close(fd);
        throw std::system_error(e, std::generic_category(), what + interface);
    };
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, interface.c_str(), IFNAMSIZ - 1);
    if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) fail("CAN interface ");
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                     static_cast<socklen_t>(filters.size_bytes())) < 0)
        fail("CAN filter on ");
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifr.ifr_ifindex;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0)
        fail("bind to CAN interface ");
    return fd;
}

}  // namespace sprayd::daemon

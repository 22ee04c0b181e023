#include "can_plant_io.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <bit>
#include <cerrno>
#include <cmath>
#include <limits>

#include "can_socket.hpp"

namespace sprayd::daemon {

int open_socketcan(const can::PlantFrameLayout& l) {
    can_filter f{};
    f.can_id = can::wire_id(l.pressure_id, l.pressure_extended);
    f.can_mask = (l.pressure_extended ? CAN_EFF_MASK : CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    return open_can_raw(l.interface, f);
}

CanPlantIo::CanPlantIo(int fd, const can::PlantFrameLayout& layout, int sections,
                       int nozzles_per_section)
    : fd_(fd), layout_(layout), sections_(sections), per_section_(nozzles_per_section) {
    ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

CanPlantIo::~CanPlantIo() {
    if (fd_ >= 0) ::close(fd_);
}

int CanPlantIo::nozzles_for(std::uint32_t sections) const {
    const std::uint32_t valid = sections_ >= 32 ? ~0u : ((1u << sections_) - 1u);
    return std::popcount(sections & valid) * per_section_;
}

double CanPlantIo::true_valve_deg() const {
    return std::numeric_limits<double>::quiet_NaN();
}

PlantStatus CanPlantIo::read(double, PlantReading& r) {
    r.pressure_fresh = false;
    r.speed_valid = false;
    r.section_request = false;
    r.stall_s = 0.0;
    PlantStatus st;
    can_frame f{};
    // Drain what arrived, never blocking and never more than a bounded number of frames.
    for (int k = 0; k < kMaxFramesPerRead; ++k) {
        const ssize_t n = ::recv(fd_, &f, sizeof f, MSG_DONTWAIT);
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) break;
        if (n < 0 || n == 0) {
            st = {n == 0 ? PlantFault::end_of_stream : PlantFault::receive, n == 0 ? 0 : errno};
            ++receive_failures_;
            break;
        }
        if (static_cast<std::size_t>(n) != sizeof f) {
            ++frames_ignored_;  // not a can_frame
            continue;
        }
        if (auto p = can::decode_pressure(f, layout_)) {
            last_pa_ = *p;
            r.pressure_fresh = true;
            ++frames_in_;
        } else {
            ++frames_ignored_;
        }
    }
    r.pressure_pa = last_pa_;
    return st;
}

PlantStatus CanPlantIo::write(double t_s, double, double voltage_v, std::uint32_t sections) {
    PlantStatus st;
    const can_frame m = can::encode_motor(voltage_v, layout_);
    if (const ssize_t n = ::send(fd_, &m, sizeof m, MSG_DONTWAIT | MSG_NOSIGNAL); n != sizeof m) {
        ++send_failures_;
        st = {PlantFault::motor_send, n < 0 ? errno : 0};
    }
    // Section valves: on every change, and every 100 ms so a restarted node learns them.
    if (layout_.sections_id != 0 &&
        (sections != sent_sections_ || t_s - sections_sent_at_ >= 0.1)) {
        const can_frame s = can::encode_sections(sections, layout_);
        if (const ssize_t n = ::send(fd_, &s, sizeof s, MSG_DONTWAIT | MSG_NOSIGNAL);
            n == sizeof s) {
            sent_sections_ = sections;
            sections_sent_at_ = t_s;
        } else {
            ++send_failures_;
            if (st.ok()) st = {PlantFault::sections_send, n < 0 ? errno : 0};
        }
    }
    return st;
}

}  // namespace sprayd::daemon

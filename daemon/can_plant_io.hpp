// The real sprayer on CAN: the transducer's frames in, the motor driver's and the section
// valves' frames out, on a SocketCAN raw socket. The same read/write path runs over any
// socket that carries `struct can_frame` records (the tests use a SOCK_SEQPACKET pair).
#pragma once

#include <cstdint>
#include <string>

#include "can/plant_frames.hpp"
#include "plant_io.hpp"

namespace sprayd::daemon {

/// Opens a CAN_RAW socket bound to `interface`, non-blocking, with a kernel filter that passes
/// only the transducer's identifier. Throws std::system_error naming the interface.
int open_socketcan(const can::PlantFrameLayout& layout);

class CanPlantIo final : public PlantIo {
  public:
    /// Takes ownership of `fd` (a CAN_RAW socket or a test's socketpair end).
    CanPlantIo(int fd, const can::PlantFrameLayout& layout, int sections, int nozzles_per_section);
    ~CanPlantIo() override;
    CanPlantIo(const CanPlantIo&) = delete;
    CanPlantIo& operator=(const CanPlantIo&) = delete;

    std::string_view name() const override { return "can"; }
    /// Takes at most kMaxFramesPerRead frames (the newest transducer frame wins); the rest
    /// wait for the next period.
    PlantStatus read(double t_s, PlantReading& r) override;
    PlantStatus write(double t_s, double dt_s, double voltage_v, std::uint32_t sections) override;
    int nozzles_for(std::uint32_t sections) const override;
    int nozzles_total() const override { return sections_ * per_section_; }
    double true_valve_deg() const override;

    std::uint64_t frames_in() const { return frames_in_; }
    std::uint64_t frames_ignored() const { return frames_ignored_; }
    std::uint64_t send_failures() const { return send_failures_; }
    std::uint64_t receive_failures() const { return receive_failures_; }
    // A transducer at 1 kHz puts one frame in a period; 64 leave room for a burst.
    static constexpr int kMaxFramesPerRead = 64;

  private:
    int fd_;
    can::PlantFrameLayout layout_;
    int sections_;
    int per_section_;
    double last_pa_ = 0.0;
    std::uint32_t sent_sections_ = 0xFFFFFFFFu;
    double sections_sent_at_ = -1.0;
    std::uint64_t frames_in_ = 0, frames_ignored_ = 0, send_failures_ = 0, receive_failures_ = 0;
};

}  // namespace sprayd::daemon

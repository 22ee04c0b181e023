// The tractor's speed from ISOBUS / J1939 frames on SocketCAN (Wheel-based, Ground-based or
// Machine Selected Speed, or CCVS), read without blocking from the control loop.
#pragma once

#include <linux/can.h>

#include <atomic>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "can/speed_arbiter.hpp"

#include "speed/selector.hpp"
#include "speed_source.hpp"

namespace sprayd::daemon {

struct CanSpeedConfig {
    std::string interface = "can0";
    std::string message = "auto";  // auto, wheel, ground, machine_selected, ccvs
    int source_address = -1;                   // only frames from this SA; -1: any
};

/// The PGN of a message name; 0 for an unknown one (and for "auto").
std::uint32_t speed_pgn(const std::string& message);
/// The PGNs a message setting follows, best first: "auto" is Machine Selected Speed, then
/// ground-based, then wheel-based, then CCVS.
std::vector<std::uint32_t> speed_pgns(const std::string& message);
/// The message name of a speed PGN ("machine_selected", ...), "" for another.
std::string speed_message_name(std::uint32_t pgn);
/// A frame of one of the four speed messages, decoded; nullopt for any other frame.
std::optional<can::SpeedFrame> speed_frame_of(const can_frame& f);

/// What one frame says of the speed for the configured message and source address: nullopt
/// when the frame is not ours; else the forward speed in km/h, or an empty value when it says
/// reverse, error or not available. Shared by the live and the replayed source.
std::optional<std::optional<double>> speed_of_frame(const can_frame& f, std::uint32_t pgn,
                                                    int source_address);

/// A CAN_RAW socket on `c.interface` whose kernel filter passes only the configured PGN (and
/// source address). Throws std::system_error naming the interface.
int open_socketcan_speed(const CanSpeedConfig& c);

class CanSpeedSource final : public SpeedSource {
  public:
    /// Takes ownership of `fd` (a CAN_RAW socket, or a test's socketpair end).
    CanSpeedSource(int fd, const CanSpeedConfig& c);
    ~CanSpeedSource() override;
    CanSpeedSource(const CanSpeedSource&) = delete;
    CanSpeedSource& operator=(const CanSpeedSource&) = delete;

    /// Drains the frames that arrived (at most kMaxFramesPerPoll); updates `r` with the newest
    /// one of ours (stamped with loop time `t_s`). Real-time safe: never blocks, never
    /// allocates. A socket that fails or reaches its end gives no more readings: the source
    /// goes stale and the selector falls back.
    void poll(double t_s, speed::Reading& r) override;
    std::string describe() const override;
    /// The message and the sender followed (status "speed_can"); from any thread.
    void add_status(nlohmann::json& status) const override;
    static constexpr int kMaxFramesPerPoll = 64;

    std::uint64_t accepted() const { return accepted_; }
    std::uint64_t ignored() const { return ignored_; }
    /// Receive errors other than "nothing more", and the end of the stream.
    std::uint64_t failures() const { return failures_; }

  private:
    int fd_;
    CanSpeedConfig cfg_;
    can::SpeedArbiter arbiter_;
    std::uint64_t accepted_ = 0, ignored_ = 0, failures_ = 0;
    std::atomic<std::uint32_t> followed_pgn_{0};
    std::atomic<int> followed_source_{-1};
};

}  // namespace sprayd::daemon

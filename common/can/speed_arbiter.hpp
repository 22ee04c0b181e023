// Which ISOBUS speed the "can" source follows when a tractor sends several: the messages in
// order of preference (Machine Selected Speed, then ground-based, then wheel-based, then CCVS,
// for message = "auto"; the one configured otherwise) and, among the senders of a message,
// one sender held to while it sends valid speed. A second ECU that sends "not available"
// (a real tractor may have two) never knocks out the one that sends a speed; a better message
// with a valid speed takes over at once. Pure logic, no allocation: stepped by the 1 kHz loop.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>

namespace sprayd::can {

/// One speed frame, decoded: its PGN, its sender, and the forward speed (empty: reverse,
/// error or not available).
struct SpeedFrame {
    std::uint32_t pgn = 0;
    std::uint8_t source = 0;
    std::optional<double> kmh;
};

class SpeedArbiter {
  public:
    /// `pgns`: the messages followed, best first (at most kMaxMessages). `source_address` >= 0
    /// follows that sender only. `stale_s`: a sender with no valid speed for this long is
    /// given up for another that has one.
    SpeedArbiter(std::span<const std::uint32_t> pgns, int source_address, double stale_s);

    /// A frame that arrived at `t_s`: the reading to pass on, or nullopt when the frame is not
    /// from the sender followed (or not one of the messages).
    std::optional<std::optional<double>> take(double t_s, const SpeedFrame& f);

    struct Sender {
        std::uint32_t pgn = 0;  // 0: none yet
        int source = -1;
    };
    Sender followed() const { return followed_; }

    static constexpr std::size_t kMaxMessages = 4;
    static constexpr std::size_t kMaxSenders = 16;

  private:
    struct Track {
        std::uint32_t pgn = 0;
        int source = -1;
        double valid_t_s = -1e300;  // the last valid speed
        double seen_t_s = -1e300;
    };
    int rank(std::uint32_t pgn) const;  // -1: not followed
    Track& track(std::uint32_t pgn, int source, double t_s);
    bool fresh(const Track& t, double now_s) const { return now_s - t.valid_t_s <= stale_s_; }

    std::array<std::uint32_t, kMaxMessages> pgns_{};
    std::size_t n_pgns_ = 0;
    int source_address_;
    double stale_s_;
    std::array<Track, kMaxSenders> tracks_{};
    Sender followed_;
};

}  // namespace sprayd::can

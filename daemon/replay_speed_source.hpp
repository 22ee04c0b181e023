// The tractor's speed from a `candump -l` log, at the log's own timing: for reproducing a field
// day and for tests. A thread of its own paces the frames; the control loop only reads the
// newest speed, without waiting.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "can/candump.hpp"
#include "can_speed_source.hpp"
#include "speed/selector.hpp"
#include "speed_mailbox.hpp"
#include "speed_source.hpp"

namespace sprayd::daemon {

class ReplaySpeedSource final : public SpeedSource {
  public:
    /// Reads the whole log; throws config::ConfigError naming the file and line of a bad line.
    /// `time_scale` 1 replays at the log's timing, 2 twice as fast; 0 as fast as possible:
    /// each of our frames is handed to the control loop in a period of its own, none lost.
    ReplaySpeedSource(const std::string& file, const CanSpeedConfig& filter,
                      double time_scale = 1.0);
    ~ReplaySpeedSource() override;
    ReplaySpeedSource(const ReplaySpeedSource&) = delete;
    ReplaySpeedSource& operator=(const ReplaySpeedSource&) = delete;

    void start() override;
    void stop() override;
    /// Real-time safe: the newest speed, stamped with loop time `t_s` when it is new.
    void poll(double t_s, speed::Reading& r) override { box_.poll(t_s, r); }
    std::string describe() const override;

    std::size_t frames() const { return frames_.size(); }
    std::size_t ours() const { return ours_; }
    bool finished() const { return finished_.load(); }

  private:
    void run();

    std::string file_;
    std::vector<can::LoggedFrame> frames_;
    CanSpeedConfig filter_;
    double scale_;
    std::size_t ours_ = 0;
    std::thread thread_;
    std::atomic<bool> running_{false}, finished_{false};
    SpeedMailbox box_;
};

}  // namespace sprayd::daemon

// What every speed input the loop polls has in common (the ISOBUS frames, gpsd, a replayed
// log). The simulated sprayer's speed comes with the plant reading and the typed speed with a
// command, so neither needs a class. The loop holds the sources in an array indexed by
// speed::Source; daemon/speed_sources.cpp builds them, one line per source.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "speed/selector.hpp"

namespace sprayd::daemon {

class SpeedSource {
  public:
    virtual ~SpeedSource() = default;
    /// Starts a thread of its own where the source needs one (before the loop polls it).
    virtual void start() {}
    virtual void stop() {}
    /// Updates `r` (stamped with loop time `t_s`) with the newest reading that arrived since
    /// the last call. Real-time safe: never blocks, never allocates, bounded work.
    virtual void poll(double t_s, speed::Reading& r) = 0;
    /// What the source reads, for the log at start-up.
    virtual std::string describe() const = 0;
    /// Adds what `status` shows of the source (the io thread; read atomics only).
    virtual void add_status(nlohmann::json& status) const { (void)status; }
};

}  // namespace sprayd::daemon

// The newest speed from a source that runs in a thread of its own (gpsd, a replayed log),
// handed to the control loop without locks: a sequence lock around two words. The writer
// never waits; the loop never waits either, and skips a reading that was being written.
#pragma once

#include <atomic>
#include <cstdint>

#include "speed/selector.hpp"

namespace sprayd::daemon {

class SpeedMailbox {
  public:
    /// Writer side (one thread): a forward speed, or `valid` false for "no speed here".
    void publish(double kmh, bool valid) {
        seq_.fetch_add(1, std::memory_order_acq_rel);  // odd: writing
        kmh_.store(kmh, std::memory_order_relaxed);
        valid_.store(valid, std::memory_order_relaxed);
        seq_.fetch_add(1, std::memory_order_release);  // even: done
    }

    /// Loop side, real-time safe: updates `r` (stamped with loop time `t_s`) when a reading
    /// arrived since the last call. Returns whether it did.
    bool poll(double t_s, speed::Reading& r) {
        const std::uint64_t s1 = seq_.load(std::memory_order_acquire);
        if (s1 == seen_ || (s1 & 1u)) return false;
        const double kmh = kmh_.load(std::memory_order_relaxed);
        const bool valid = valid_.load(std::memory_order_relaxed);
        std::atomic_thread_fence(std::memory_order_acquire);
        if (seq_.load(std::memory_order_relaxed) != s1) return false;  // written meanwhile
        seen_ = s1;
        consumed_.store(s1, std::memory_order_release);
        r = {t_s, kmh, valid};
        return true;
    }

    /// Writer side: whether the loop has taken the newest reading.
    bool taken() const {
        return consumed_.load(std::memory_order_acquire) == seq_.load(std::memory_order_acquire);
    }

  private:
    std::atomic<std::uint64_t> seq_{0};
    std::atomic<double> kmh_{0.0};
    std::atomic<bool> valid_{false};
    std::atomic<std::uint64_t> consumed_{0};
    std::uint64_t seen_ = 0;  // the loop's own
};

}  // namespace sprayd::daemon

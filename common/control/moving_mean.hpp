// A moving mean over a fixed window of samples: what a controller reads the pressure through
// to see past the pump's 23 Hz ripple (one ripple period averages it out). The ring is sized
// once; push() never allocates.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace sprayd::control {

class MovingMean {
  public:
    MovingMean(double window_s, double dt_s)
        : ring_(static_cast<std::size_t>(std::max(1.0, std::round(window_s / dt_s))), 0.0) {}

    /// Forgets the past: every sample so far was `v`.
    void fill(double v) {
        std::fill(ring_.begin(), ring_.end(), v);
        sum_ = v * static_cast<double>(ring_.size());
        pos_ = 0;
    }

    /// Adds a sample and returns the mean of the window that ends with it.
    double push(double v) {
        sum_ += v - ring_[pos_];
        ring_[pos_] = v;
        pos_ = (pos_ + 1) % ring_.size();
        return mean();
    }

    double mean() const { return sum_ / static_cast<double>(ring_.size()); }

  private:
    std::vector<double> ring_;
    double sum_ = 0.0;
    std::size_t pos_ = 0;
};

}  // namespace sprayd::control

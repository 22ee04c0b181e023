// The period of the pump's ripple, found from the pressure signal itself.
//
// A two-piston pump ripples at twice its shaft speed: 15 Hz at 450 rpm, 23 Hz at 690 rpm,
// 33 Hz at 1000 rpm PTO, and the engine speed changes in the field. A moving mean averages the
// ripple out only over a whole period, so the period is measured: the average magnitude
// difference D(L) = mean |x[n] - x[n-L]| over the last `span` samples is smallest at the
// period. One lag is evaluated per sample (bounded work, no allocation after construction);
// once every lag of the range has been seen, the smallest lag whose D is a clear minimum
// becomes the estimate. A signal without a clear periodic dip (no ripple, a move dominating)
// leaves the estimate where it was.
#pragma once

#include <cstddef>
#include <vector>

namespace sprayd::control {

class RipplePeriod {
  public:
    /// Periods from `min_s` to `max_s` are searched; `initial_s` holds until one is measured.
    RipplePeriod(double min_s, double max_s, double initial_s, double dt_s, double span_s = 0.12);

    void push(double x);
    /// The current estimate, in samples (at least 1).
    std::size_t period_samples() const { return period_; }
    /// Forgets the signal (not the estimate).
    void clear();
    std::size_t max_samples() const { return lag_max_; }

  private:
    double amdf(std::size_t lag) const;
    void choose();

    std::vector<double> ring_;  // the last span + lag_max samples
    std::vector<double> d_;     // D(L) for L in [lag_min, lag_max]
    std::size_t pos_ = 0;
    std::size_t filled_ = 0;
    std::size_t lag_min_, lag_max_, span_;
    std::size_t next_ = 0;  // the next lag to evaluate, as an index into d_
    std::size_t period_;
};

}  // namespace sprayd::control

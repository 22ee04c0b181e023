#include "control/ripple_period.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::control {

namespace {
std::size_t samples(double s, double dt_s) {
    return static_cast<std::size_t>(std::max(1.0, std::round(s / dt_s)));
}
}  // namespace

RipplePeriod::RipplePeriod(double min_s, double max_s, double initial_s, double dt_s, double span_s)
    : lag_min_(samples(min_s, dt_s)),
      lag_max_(std::max(samples(max_s, dt_s), samples(min_s, dt_s) + 2)),
      span_(samples(span_s, dt_s)),
      period_(samples(initial_s, dt_s)) {
    ring_.assign(span_ + lag_max_, 0.0);
    d_.assign(lag_max_ - lag_min_ + 1, 0.0);
}

void RipplePeriod::clear() {
    filled_ = 0;
    next_ = 0;
}

double RipplePeriod::amdf(std::size_t lag) const {
    // ring_[pos_ - 1] is the newest sample.
    const std::size_t n = ring_.size();
    double sum = 0.0;
    for (std::size_t i = 1; i <= span_; ++i) {
        const std::size_t a = (pos_ + n - i) % n;
        const std::size_t b = (pos_ + n - i - lag) % n;
        sum += std::abs(ring_[a] - ring_[b]);
    }
    return sum / static_cast<double>(span_);
}

void RipplePeriod::push(double x) {
    ring_[pos_] = x;
    pos_ = (pos_ + 1) % ring_.size();
    if (filled_ < ring_.size()) {
        ++filled_;
        return;
    }
    d_[next_] = amdf(lag_min_ + next_);
    if (++next_ == d_.size()) {
        next_ = 0;
        choose();
    }
}

void RipplePeriod::choose() {
    const auto [lo, hi] = std::minmax_element(d_.begin(), d_.end());
    double mean = 0.0;
    for (double v : d_)
        mean += v;
    mean /= static_cast<double>(d_.size());
    // No clear periodic dip: a steady flow, noise, or a move that swamps the ripple.
    if (mean <= 0.0 || *lo > 0.6 * mean || *hi <= *lo) return;
    // The first dip near the deepest one: multiples of the period dip as deep. Only a dip inside
    // the range counts: a pressure that moves makes D grow with the lag, a minimum at the edge.
    const double near = *lo + 0.25 * (mean - *lo);
    for (std::size_t i = 1; i + 1 < d_.size(); ++i) {
        if (d_[i] <= d_[i - 1] && d_[i] <= d_[i + 1] && d_[i] <= near) {
            period_ = lag_min_ + i;
            return;
        }
    }
}

}  // namespace sprayd::control

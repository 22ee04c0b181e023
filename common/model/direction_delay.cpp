#include "model/direction_delay.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace sprayd::model {

DirectionDelay::DirectionDelay(double closing_s, double opening_s, double slew, double sample_dt_s)
    : closing_s_(closing_s),
      opening_s_(opening_s),
      longest_s_(std::max(closing_s, opening_s)),
      slew_(std::min(slew, 1.0)) {
    assert(sample_dt_s > 0.0);
    const double longest = std::max(closing_s, opening_s);
    // Four times the samples strictly needed: callers may step finer than they said.
    const auto n = static_cast<std::size_t>(std::ceil(longest / sample_dt_s)) * 4 + 16;
    buf_.resize(n);
    reset(0.0, 0.0);
}

void DirectionDelay::set_delays(double closing_s, double opening_s) {
    closing_s_ = std::clamp(closing_s, 0.0, 2.0 * longest_s_);
    opening_s_ = std::clamp(opening_s, 0.0, 2.0 * longest_s_);
}

void DirectionDelay::reset(double t_s, double x) {
    // Two samples: "forever" before t_s and at t_s, so that t - h before t_s reads x exactly.
    count_ = 2;
    cursor_ = 0;
    buf_[0] = {t_s - 1e9, x};
    buf_[1] = {t_s, x};
    dir_ = -1;
    h_ = opening_s_;
    t_last_ = t_s;
    out_ = x;
}

void DirectionDelay::push(double t_s, double x, int direction) {
    if (direction != 0) dir_ = direction > 0 ? 1 : -1;
    const double target = dir_ > 0 ? closing_s_ : opening_s_;
    const double dt = std::max(0.0, t_s - t_last_);
    const double max_change = slew_ * dt;
    h_ += std::clamp(target - h_, -max_change, max_change);
    t_last_ = t_s;

    buf_[count_ % buf_.size()] = {t_s, x};
    ++count_;
    const std::size_t oldest = count_ > buf_.size() ? count_ - buf_.size() : 0;
    if (cursor_ < oldest) cursor_ = oldest;

    const double tau = t_s - h_;
    while (cursor_ + 1 < count_ && at(cursor_ + 1).t <= tau)
        ++cursor_;
    const Sample& a = at(cursor_);
    if (cursor_ + 1 < count_) {
        const Sample& b = at(cursor_ + 1);
        const double w = b.t > a.t ? std::clamp((tau - a.t) / (b.t - a.t), 0.0, 1.0) : 1.0;
        out_ = a.x + w * (b.x - a.x);
    } else {
        out_ = a.x;
    }
}

}  // namespace sprayd::model

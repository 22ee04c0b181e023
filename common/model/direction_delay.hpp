// The compliant motor mount of section III: the return sees the valve angle x1(t - h(t)), where
// h is one delay while the valve last moved towards closing and another while it last moved
// towards opening.
//
// When the direction changes, h moves to its new value at a bounded rate |dh/dt| <= slew <= 1,
// so t - h(t) never runs backwards: after a reversal onto the longer delay the output waits
// (the slack in the mount is taken up), onto the shorter one it catches up at up to twice the
// speed. From rest, a move reaches the output exactly h later. The buffer is allocated once at
// construction; push() and output() never allocate.
#pragma once

#include <cstddef>
#include <vector>

namespace sprayd::model {

class DirectionDelay {
  public:
    /// `sample_dt_s` is the smallest spacing at which push() will be called.
    DirectionDelay(double closing_s, double opening_s, double slew, double sample_dt_s);

    /// Forgets the history: the valve has been at `x` forever; h starts at the opening delay.
    void reset(double t_s, double x);

    /// Records the angle `x` at time `t_s` (increasing). `direction` is +1 while closing, -1
    /// while opening and 0 at rest (the last direction is kept).
    void push(double t_s, double x, int direction);

    /// x1(t - h(t)) at the time of the last push.
    /// New delays for the directions from now on (h moves to them at the slew rate, as on a
    /// reversal); each at most twice the longest given to the constructor (the buffer holds four
    /// times it).
    void set_delays(double closing_s, double opening_s);

    double output() const { return out_; }
    double delay_s() const { return h_; }
    int last_direction() const { return dir_; }

  private:
    struct Sample {
        double t;
        double x;
    };
    const Sample& at(std::size_t k) const { return buf_[k % buf_.size()]; }

    double closing_s_;
    double opening_s_;
    double longest_s_;
    double slew_;
    std::vector<Sample> buf_;
    std::size_t count_ = 0;   // samples pushed since reset
    std::size_t cursor_ = 0;  // index of the newest sample not after t - h
    double h_ = 0.0;
    double t_last_ = 0.0;
    double out_ = 0.0;
    int dir_ = -1;
};

}  // namespace sprayd::model

// The one place that knows about ncurses: it puts a Frame on the screen (colours, or bold and
// reverse without them) and reads keys without waiting.
#pragma once

#include <vector>

#include "frame.hpp"

namespace sprayd::spraytop {

class Terminal {
  public:
    /// Takes over the terminal. `monochrome`: no colours even where the terminal has them.
    /// Throws std::runtime_error if the terminal cannot be used (TERM unknown).
    explicit Terminal(bool monochrome);
    ~Terminal();
    Terminal(const Terminal&) = delete;
    Terminal& operator=(const Terminal&) = delete;

    int width() const;
    int height() const;
    bool colour() const { return colour_; }
    bool unicode() const { return unicode_; }

    void draw(const Frame& frame);
    /// The next draw repaints every cell, for a screen something else has scribbled on.
    void repaint();
    void beep();

    struct Input {
        std::vector<int> keys;  // characters, and key:: codes (input.hpp)
        bool resized = false;
    };
    /// Whatever keys are waiting; never blocks.
    Input read();

  private:
    bool colour_ = false;
    bool unicode_ = true;
};

}  // namespace sprayd::spraytop

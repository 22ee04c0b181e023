// The calibration screen (docs/CALIBRATE.md): the run's phase, percent and what it measures,
// then the result beside the design the controllers run on, each estimate with its sd or the
// reason it was refused; the stored calibration when no result waits.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "frame.hpp"
#include "input.hpp"
#include "model.hpp"

namespace sprayd::spraytop {

/// Draws the screen over the rectangle x, y, w, h.
void calibrate_screen(Frame& f, const Model& model, const Ui& ui, int x, int y, int w, int h);

/// The key bar while the screen is open.
std::vector<std::pair<std::string, std::string>> calibrate_key_bar(const Model& model,
                                                                   const Ui& ui);

}  // namespace sprayd::spraytop

// The whole screen as a function of the model and the UI state: no terminal, no clock, no
// socket. spraytop draws what this returns; the tests read it as text.
#pragma once

#include "frame.hpp"
#include "input.hpp"
#include "model.hpp"

namespace sprayd::spraytop {

inline constexpr int kMinWidth = 80;
inline constexpr int kMinHeight = 24;

Frame render(const Model& model, const Ui& ui, int width, int height);

/// How many points across the plot has at this terminal width (for the history request).
int plot_points_across(int width);

}  // namespace sprayd::spraytop

// From a sequence's record to the valve and circuit it measured (docs/CALIBRATE.md): every
// estimate with its standard deviation, or the reason the data could not tell it.
#pragma once

#include <string>
#include <vector>

#include "calibrate/fit.hpp"
#include "calibrate/sequence.hpp"
#include "control/controller.hpp"
#include "model/plant_params.hpp"

namespace sprayd::calibrate {

struct Result {
    Estimate km_open, km_close;  // K_m (16) per direction, deg/(V s)
    Estimate c0_open, c1_open, c0_close, c1_close;  // the dead zone (17) per direction, V
    Estimate delay_open_s, delay_close_s;           // the mount's delay (5) per direction
    Estimate lag_s;                                 // the hydraulics' first-order lag
    Estimate alpha, beta, gamma;                    // (20): sqrt(Pa), sqrt(Pa) deg, deg
    Estimate ripple_hz;                             // the pump's ripple (12)
    double lag_at_bar = 0.0;  // the mean pressure the lag was measured at
    // True: K_m, beta, gamma come from the angle reference (the open end stop); false: they are
    // relative to [design]'s K_m (control behaves the same, the numbers are not the valve's).
    bool angle_reference = false;
    double e_max = 0.0;           // Theorem 2 (35) for the larger delay
    control::Gains suggested;     // for paper-smc: E h_max = 1/e, a, h-hat = h_max
    double duration_s = 0.0;
    std::vector<std::string> notes;  // what a technician should know about this run
};

/// Fits everything a complete record holds. `design` gives the valve's geometry (the angle at
/// which the return opens, -beta/alpha of (20)) and the first guesses.
Result identify(const Record& rec, const model::ReducedParams& design);

/// The reduced model the controllers get: per-direction values averaged (the controllers take
/// one K_m and one dead zone), anything refused kept from `design`.
model::ReducedParams design_from(const Result& r, const model::ReducedParams& design);

/// What a result is measured against on the simulated sprayer: the plant's own constants with
/// every nozzle open (the boom is open during the sequence), and its lag at `at_bar`.
Result truth_of(const model::PlantParams& plant, double at_bar);

}  // namespace sprayd::calibrate

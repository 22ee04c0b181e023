// The commissioning sequence's limits and timings: the [calibrate] table of sprayd.toml
// (docs/CALIBRATE.md).
#pragma once

#include "config/toml_reader.hpp"

namespace sprayd::calibrate {

struct CalibrateParams {
    double min_bar = 1.0;      // the holds stay within min_bar .. max_bar ...
    double max_bar = 5.0;      // ... and the sequence stops above max_bar + margin_bar
    double margin_bar = 0.3;   // ripple and overshoot allowed past the limits before stopping
    double max_s = 120.0;      // the whole sequence, at most
    double voltage_max_v = 12.0;
    double ripple_s = 1.5;     // the first hold: the ripple, the noise
    int probes = 8;            // breakaway: bisection steps per direction
    double probe_s = 0.06;     // each probe's pulse ...
    double probe_hold_s = 0.9; // ... and the hold that shows whether it moved
    double step_bar = 0.6;     // the pressure change each speed and map pulse aims at
    double pulse_hold_s = 1.6; // the hold after each of them (delay, lag, the steady point)
    int map_points = 6;        // steady points of (20) beyond the speed pulses
    // The angle reference: drive the valve onto its open end stop, then close it back to the
    // range. Without it K_m, beta and gamma are known only relative to [design]'s K_m.
    bool open_stop = true;
    double open_stop_s = 12.0;   // open drive after the pressure has gone (reaches the stop)
    double open_stop_deg = 0.0;  // where the open end stop is
};

/// Reads `[calibrate]` over `p`; problems go to the reader.
void read_calibrate_params(config::TableReader& t, CalibrateParams& p);

}  // namespace sprayd::calibrate

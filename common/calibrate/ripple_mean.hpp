// The held mean pressure of a circuit whose pump ripples (docs/CALIBRATE.md, The map with the
// ripple): the flows through the orifices are square roots of the pressure and the relief valve
// cracks on the ripple's peaks, so the mean pressure is not the pressure (20) gives for the pump's
// mean flow. The node is simulated over the pump's periods with what the sequence measured (the
// ripple's frequency, the accumulator's lag, the hose's section) and the ratio of the two read off.
#pragma once

#include <span>

namespace sprayd::calibrate {

/// What the ripple's effect on the mean depends on, all measured but the pump's and the relief
/// valve's shapes (the circuit's, docs/MODEL.md).
struct RippleCircuit {
    double ripple_hz = 0.0;       // the pump's ripple, its base harmonic (12); 0: no ripple
    double lag_s = 0.0;           // the accumulator's time constant 2 p C(p) / K_p ...
    double lag_at_bar = 3.0;      // ... at this pressure (it follows accumulator_lag_factor)
    double hose_hz = 10.0;        // the hose's second-order section (6)-(7)
    double hose_damping = 0.6;
    double alpha_sqrt_bar = 0.0;  // (20)'s alpha: the nozzles take sqrt(p_y) / alpha (0: none)
    double ripple_depth = 1.0;    // 1: the flow of (12) as written, 0: a steady flow
};

/// sqrt of the transducer's mean pressure over the pump's periods, held where (20) puts the
/// steady-flow pressure at `s_map` sqrt(bar), divided by `s_map`: 1 without ripple.
double ripple_mean_ratio(double s_map, const RippleCircuit& c);

/// The transducer's ripple at that hold: the amplitude (bar) of its base harmonic.
double ripple_amplitude_bar(double s_map, const RippleCircuit& c);

/// The pump's shaft phase at the first sample of `raw_bar` (the transducer's pressure, unfiltered,
/// held near `s_map`): the phase of the record's base harmonic against the circuit's with the
/// shaft at 0, halved (the ripple runs at twice the shaft). For fit_pulse_response's
/// `pump_phase_rad`; 0 where the circuit has no ripple.
double pump_phase_rad(std::span<const double> raw_bar, double dt_s, double s_map,
                      const RippleCircuit& c);

}  // namespace sprayd::calibrate

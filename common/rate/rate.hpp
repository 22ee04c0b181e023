// Rate to pressure: the litres per hectare the operator asks for, at the tractor's speed, as a
// boom pressure (README.md, "A first session": rate mode):  p = p_ref (q / q_ref)^(1/exponent),  q
// = rate v w / 600.
#pragma once

namespace sprayd::rate {

struct NozzleRating {
    double flow_lpm = 1.58;     // q_ref of one nozzle ...
    double pressure_bar = 3.0;  // ... at p_ref (an ISO 04 flat fan)
    double exponent = 0.5;      // q grows with p^exponent (0.5 for a turbulent orifice)
    double spacing_m = 0.5;     // nozzle spacing on the boom
};

/// L/min one nozzle must deliver for `rate_lha` at `speed_kmh`: rate v w / 600.
double nozzle_flow_lpm(const NozzleRating& n, double rate_lha, double speed_kmh);
/// The pressure that makes a nozzle deliver `flow_lpm`.
double pressure_for_flow_bar(const NozzleRating& n, double flow_lpm);
/// The pressure for `rate_lha` at `speed_kmh`.
double pressure_for_rate_bar(const NozzleRating& n, double rate_lha, double speed_kmh);
/// The rate that `pressure_bar` gives at `speed_kmh` (0 when standing).
double rate_for_pressure_lha(const NozzleRating& n, double pressure_bar, double speed_kmh);

}  // namespace sprayd::rate

#include "rate/rate.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::rate {

double nozzle_flow_lpm(const NozzleRating& n, double rate_lha, double speed_kmh) {
    // L/ha * km/h * m = 1e-4 L/m^2 * 1000/60 m/min * m  ->  L/min / 600
    return rate_lha * speed_kmh * n.spacing_m / 600.0;
}

double pressure_for_flow_bar(const NozzleRating& n, double flow_lpm) {
    if (flow_lpm <= 0.0) return 0.0;
    return n.pressure_bar * std::pow(flow_lpm / n.flow_lpm, 1.0 / n.exponent);
}

double pressure_for_rate_bar(const NozzleRating& n, double rate_lha, double speed_kmh) {
    return pressure_for_flow_bar(n, nozzle_flow_lpm(n, rate_lha, speed_kmh));
}

double rate_for_pressure_lha(const NozzleRating& n, double pressure_bar, double speed_kmh) {
    if (speed_kmh <= 0.0 || pressure_bar <= 0.0) return 0.0;
    const double q = n.flow_lpm * std::pow(pressure_bar / n.pressure_bar, n.exponent);
    return q * 600.0 / (speed_kmh * n.spacing_m);
}

}  // namespace sprayd::rate

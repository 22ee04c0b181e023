// A plant of the population benchmark by its factors, in the order `spraybench control --scenario
// population --detail` prints them; what is not given stays as sim::PopulationPlant has it.
#pragma once

#include "sim/control_benchmark.hpp"

namespace sprayd::test {

inline sim::PopulationPlant population_factors(double km, double coulomb, double stiction,
                                               double closing_s, double opening_s, double gas_l,
                                               double rpm = sim::PopulationPlant{}.pump_rpm,
                                               double flow = 1.0, double noise = 1.0) {
    sim::PopulationPlant p;
    p.km_scale = km;
    p.coulomb_scale = coulomb;
    p.stiction_ratio = stiction;
    p.delay_closing_s = closing_s;
    p.delay_opening_s = opening_s;
    p.gas_volume_l = gas_l;
    p.pump_rpm = rpm;
    p.nozzle_flow_scale = flow;
    p.noise_scale = noise;
    return p;
}

}  // namespace sprayd::test

#include "model/plant_params.hpp"

#include <cmath>
#include <numbers>

namespace sprayd::model {

double nozzle_resistance(const NozzleParams& n, int open) {
    // sqrt(p_ref) = R_1 q_ref for one nozzle; `open` identical nozzles in parallel: R_1 / open.
    const double r1 = std::sqrt(n.pressure_bar * kPaPerBar) / (n.flow_lpm * kM3sPerLpm);
    return r1 / static_cast<double>(open);
}

ReducedParams reduce(const PlantParams& p, int nozzles_open) {
    const auto& m = p.motor;
    ReducedParams r;
    const double km_rad = m.torque_constant_nm_per_a /
                          (m.resistance_ohm * m.viscous_nm_s_per_rad +
                           m.torque_constant_nm_per_a * m.torque_constant_nm_per_a);  // (16)
    r.km_deg_per_vs = km_rad * 180.0 / std::numbers::pi;
    r.c0_v = m.coulomb_nm * m.resistance_ohm / m.torque_constant_nm_per_a;  // (17)
    r.c1_v = m.stiction_nm * m.resistance_ohm / m.torque_constant_nm_per_a;
    // Table I with the duct's DC gain G = D - C A^-1 B = 1 (see docs/MODEL.md).
    const double rn = nozzle_resistance(p.nozzle, nozzles_open);
    const double kp = p.pump.mean_flow_lpm * kM3sPerLpm;
    const double b = p.valve.return_slope;
    const double c = p.valve.return_offset;
    r.alpha = rn * kp;
    r.beta = rn * kp * c / b;
    r.gamma_deg = (rn + c) / b;
    r.delay_closing_s = p.valve.delay_closing_s;
    r.delay_opening_s = p.valve.delay_opening_s;
    r.delay_slew = p.valve.delay_slew;
    return r;
}

void read_plant_params(config::TableReader& plant, PlantParams& p) {
    {
        auto t = plant.table("motor");
        auto& m = p.motor;
        t.number("resistance_ohm", m.resistance_ohm, 0.1, 1000.0, "ohm");
        t.number("inductance_h", m.inductance_h, 1e-6, 1.0, "H");
        t.number("torque_constant_nm_per_a", m.torque_constant_nm_per_a, 1e-3, 100.0, "N m/A");
        t.number("inertia_kg_m2", m.inertia_kg_m2, 1e-6, 10.0, "kg m^2");
        t.number("viscous_nm_s_per_rad", m.viscous_nm_s_per_rad, 1e-4, 1000.0, "N m s/rad");
        t.number("coulomb_nm", m.coulomb_nm, 0.0, 100.0, "N m");
        t.number("stiction_nm", m.stiction_nm, 0.0, 100.0, "N m");
        t.number("supply_v", m.supply_v, 1.0, 48.0, "V");
        if (m.stiction_nm < m.coulomb_nm)
            t.problem("stiction_nm", "is " + config::format_number(m.stiction_nm) +
                                         "; must be at least coulomb_nm (" +
                                         config::format_number(m.coulomb_nm) + "): F_c <= F_s (3)");
        t.finish();
    }
    {
        auto t = plant.table("valve");
        auto& v = p.valve;
        t.number("return_slope", v.return_slope, 1.0, 1e9, "sqrt(Pa) s/m^3 per degree");
        t.number("return_offset", v.return_offset, -1e12, 1e12, "sqrt(Pa) s/m^3");
        t.number("return_min", v.return_min, 1.0, 1e12, "sqrt(Pa) s/m^3");
        t.number("min_deg", v.min_deg, -360.0, 360.0, "deg");
        t.number("max_deg", v.max_deg, -360.0, 360.0, "deg");
        t.number("delay_closing_s", v.delay_closing_s, 0.0, 1.0, "s");
        t.number("delay_opening_s", v.delay_opening_s, 0.0, 1.0, "s");
        t.number("delay_slew", v.delay_slew, 0.01, 1.0);
        if (v.max_deg <= v.min_deg)
            t.problem("max_deg", "is " + config::format_number(v.max_deg) +
                                     "; must be above min_deg (" +
                                     config::format_number(v.min_deg) + ")");
        t.finish();
    }
    {
        auto t = plant.table("duct");
        t.integer("order", p.duct.order, 1, kMaxDuctOrder);
        t.number("natural_hz", p.duct.natural_hz, 0.5, 500.0, "Hz");
        t.number("damping", p.duct.damping, 0.05, 5.0);
        t.finish();
    }
    {
        auto t = plant.table("accumulator");
        t.number("gas_volume_l", p.accumulator.gas_volume_l, 0.001, 100.0, "L");
        t.number("kappa", p.accumulator.kappa, 1.0, 1.67);
        t.finish();
    }
    {
        auto t = plant.table("pump");
        t.number("mean_flow_lpm", p.pump.mean_flow_lpm, 1.0, 2000.0, "L/min");
        t.number("speed_rpm", p.pump.speed_rpm, 10.0, 6000.0, "rpm");
        t.number("ripple", p.pump.ripple, 0.0, 1.0);
        t.number("phase_rad", p.pump.phase_rad, -10.0, 10.0, "rad");
        t.finish();
    }
    {
        auto t = plant.table("nozzle");
        t.number("flow_lpm", p.nozzle.flow_lpm, 0.01, 100.0, "L/min");
        t.number("pressure_bar", p.nozzle.pressure_bar, 0.1, 20.0, "bar");
        t.integer("count", p.nozzle.count, 1, 1000);
        t.finish();
    }
    {
        auto t = plant.table("check_valve");
        t.number("crack_bar", p.check_valve.crack_bar, 0.5, 50.0, "bar");
        t.number("full_flow_overpressure_bar", p.check_valve.full_flow_overpressure_bar, 0.01, 10.0,
                 "bar");
        t.finish();
    }
    {
        auto t = plant.table("sensor");
        t.number("noise_bar", p.sensor.noise_bar, 0.0, 1.0, "bar");
        int seed = static_cast<int>(p.sensor.seed);
        t.integer("seed", seed, 0, 2147483647);
        p.sensor.seed = seed;
        t.finish();
    }
    {
        auto t = plant.table("integration");
        t.number("max_substep_s", p.integration.max_substep_s, 1e-6, 0.001, "s");
        t.number("hydraulic_substep_s", p.integration.hydraulic_substep_s, 1e-6, 0.001, "s");
        t.finish();
    }
    plant.finish();
}

void read_reduced_params(config::TableReader& t, ReducedParams& r) {
    t.number("km_deg_per_vs", r.km_deg_per_vs, 0.01, 1000.0, "deg/(V s)");
    t.number("c0_v", r.c0_v, 0.0, 14.0, "V");
    t.number("c1_v", r.c1_v, 0.0, 14.0, "V");
    t.number("alpha", r.alpha, 1.0, 1e6, "sqrt(Pa)");
    t.number("beta", r.beta, -1e9, 1e9, "sqrt(Pa) deg");
    t.number("gamma_deg", r.gamma_deg, -360.0, 360.0, "deg");
    t.number("delay_closing_s", r.delay_closing_s, 0.0, 1.0, "s");
    t.number("delay_opening_s", r.delay_opening_s, 0.0, 1.0, "s");
    t.number("delay_slew", r.delay_slew, 0.01, 1.0);
    if (r.c1_v < r.c0_v)
        t.problem("c1_v", "is " + config::format_number(r.c1_v) + "; must be at least c0_v (" +
                              config::format_number(r.c0_v) + "): 0 <= c0 <= c1 (17)");
    t.finish();
}

PlantParams load_plant_params(const std::string& file) {
    const toml::table doc = config::parse_file(file);
    std::vector<config::Problem> problems;
    PlantParams p;
    config::TableReader plant(doc["plant"].as_table(), "plant", problems);
    read_plant_params(plant, p);
    config::throw_if_any(problems, file);
    return p;
}

PlantParams perturbed(const PlantParams& p, double km_scale, double deadzone_scale) {
    PlantParams q = p;
    auto& m = q.motor;
    const double bl = m.torque_constant_nm_per_a;
    const double km = bl / (m.resistance_ohm * m.viscous_nm_s_per_rad + bl * bl);
    // K_m' = k K_m  <=>  R C' + Bl^2 = Bl / (k K_m)
    m.viscous_nm_s_per_rad = (bl / (km_scale * km) - bl * bl) / m.resistance_ohm;
    m.coulomb_nm *= deadzone_scale;
    m.stiction_nm *= deadzone_scale;
    return q;
}

}  // namespace sprayd::model

// Physical parameters of the sprayer circuit (paper eqs 1-14) and the reduced constants
// (eqs 16-20, Table II) they imply.
//
// The defaults are chosen so that the quasi-steady state of the evaluation model reproduces
// Table II exactly; docs/MODEL.md derives every number. They are data: `read_plant_params`
// overrides any of them from the `[plant]` table of a TOML file, so a scenario can perturb them.
#pragma once

#include <cstdint>
#include <string>

#include "config/toml_reader.hpp"

namespace sprayd::model {

inline constexpr double kAtmospherePa = 1.0e5;  // the 10^5 of eq (8)
inline constexpr double kPaPerBar = 1.0e5;
inline constexpr double kM3sPerLpm = 1.0e-3 / 60.0;
inline constexpr int kMaxDuctOrder = 8;

/// DC motor and ball valve, referred to the valve shaft: eqs (1)-(3).
struct MotorParams {
    double resistance_ohm = 10.0;             // R
    double inductance_h = 0.005;              // L (L/R = 0.5 ms)
    double torque_constant_nm_per_a = 1.0;    // Bl (also V s/rad)
    double inertia_kg_m2 = 0.003;             // I (I/(C + Bl^2/R) = 0.9 ms)
    double viscous_nm_s_per_rad = 3.2506304;  // C: gives K_m = 1.71 deg/(V s)
    double coulomb_nm = 0.272;                // F_c: gives c0 = 2.72 V
    double stiction_nm = 0.272;               // F_s: gives c1 = 2.72 V
    double supply_v = 14.0;                   // the driver cannot exceed the tractor supply
};

/// Ball valve to the return: resistance (19) and the direction-dependent delay (5).
struct ValveParams {
    double return_slope = 37651.590;    // b_return, sqrt(Pa) s/m^3 per degree (19)
    double return_offset = -2462745.5;  // c_return, sqrt(Pa) s/m^3 (19)
    double return_min = 1.0e4;          // floor of f_return where (19) would go below it
    double min_deg = 0.0;               // end stops of the ball
    double max_deg = 90.0;
    double delay_closing_s = 0.23;  // h while the valve last moved towards closing
    double delay_opening_s = 0.15;  // h while it last moved towards opening
    double delay_slew = 1.0;        // |dh/dt| bound; 1 = the output waits, never rewinds
};

/// Flexible duct (6)-(7): a cascade of second-order sections (and one first-order section for an
/// odd order), DC gain 1.
struct DuctParams {
    int order = 2;
    double natural_hz = 9.0;
    double damping = 0.5;
};

/// Air accumulator (8)-(10): gas volume at 0 bar gauge.
struct AccumulatorParams {
    double gas_volume_l = 0.7;
    double kappa = 1.4;
};

/// Two-piston pump (12): mean flow K_p and rotation speed; the ripple's base harmonic is at
/// twice the rotation frequency (|sin| has period pi).
struct PumpParams {
    double mean_flow_lpm = 220.15818;  // K_p
    double speed_rpm = 690.0;          // 11.5 Hz -> 23 Hz ripple
    double ripple = 1.0;               // 1 = eq (12) as written, 0 = a steady flow
    double phase_rad = 0.0;            // phi
};

/// Nozzles (13): every nozzle is the same orifice; R_n follows from the open count.
struct NozzleParams {
    double flow_lpm = 1.58;     // q_ref of one nozzle ...
    double pressure_bar = 3.0;  // ... at p_ref
    int count = 48;             // nozzles on the boom (all open = Table II)
};

/// Relief (check) valve: opens at crack pressure, full pump flow at crack + overpressure.
struct CheckValveParams {
    double crack_bar = 7.0;
    double full_flow_overpressure_bar = 0.5;
};

/// Pressure transducer at the entrance of the metal duct.
struct SensorParams {
    double noise_bar = 0.002;  // standard deviation of white noise
    int64_t seed = 1;
};

struct IntegrationParams {
    double max_substep_s = 0.00025;       // valve drive (electrics ~0.5 ms, mechanics ~1 ms)
    double hydraulic_substep_s = 0.0005;  // accumulator, duct, relief valve (>= 1.4 ms)
};

struct PlantParams {
    MotorParams motor;
    ValveParams valve;
    DuctParams duct;
    AccumulatorParams accumulator;
    PumpParams pump;
    NozzleParams nozzle;
    CheckValveParams check_valve;
    SensorParams sensor;
    IntegrationParams integration;
};

/// The reduced model's constants (Table II) and its delays.
struct ReducedParams {
    double km_deg_per_vs = 1.71;  // K_m (16)
    double c0_v = 2.72;           // (17)
    double c1_v = 2.72;
    double alpha = 1.59e3;  // (20)
    double beta = -1.04e5;
    double gamma_deg = -53.9;
    double delay_closing_s = 0.23;
    double delay_opening_s = 0.15;
    double delay_slew = 1.0;
};

/// Quasi-steady-state reduction (15)-(20) of the full model with `nozzles_open` nozzles open:
/// K_m = Bl/(RC+Bl^2), c0 = F_c R/Bl, c1 = F_s R/Bl, alpha, beta, gamma from Table I.
ReducedParams reduce(const PlantParams& p, int nozzles_open);

/// Nozzle resistance R_n (13) of `open` nozzles in parallel, sqrt(Pa) s/m^3.
double nozzle_resistance(const NozzleParams& n, int open);

/// Reads `[plant]` (the table given) over `p`; problems are collected in the reader.
void read_plant_params(config::TableReader& plant, PlantParams& p);
/// Reads the reduced model's table (`[reduced]`).
void read_reduced_params(config::TableReader& t, ReducedParams& r);

/// Loads the `[plant]` table of a TOML file over the defaults; throws ConfigError.
PlantParams load_plant_params(const std::string& file);

/// Scales K_m by `k` (through C, the viscous friction) and the dead zone by `d` (through F_c and
/// F_s), keeping everything else: the robustness grid's perturbations.
PlantParams perturbed(const PlantParams& p, double km_scale, double deadzone_scale);

}  // namespace sprayd::model

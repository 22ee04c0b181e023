// The fits of the commissioning sequence (docs/CALIBRATE.md): pure functions on recorded samples,
// each result with its standard deviation and a refusal, with the reason, when the data cannot
// tell. Linear problems by least squares, the others by Gauss-Newton (Levenberg's damping), both
// with Eigen; the covariance is the residual variance times (J^T J)^-1.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace sprayd::calibrate {

/// One identified quantity: its value and standard deviation, or why it could not be told.
struct Estimate {
    double value = 0.0;
    double sd = 0.0;
    std::string refused;  // empty: identified
    bool ok() const { return refused.empty(); }
    static Estimate refuse(std::string why) { return {0.0, 0.0, std::move(why)}; }
};

/// Non-linear least squares: `residuals(theta, r)` fills r (its size fixed by the first call).
using Residuals = std::function<void(const Eigen::VectorXd& theta, Eigen::VectorXd& r)>;
/// Keeps theta inside its physical range after each step (may be empty).
using Project = std::function<void(Eigen::VectorXd& theta)>;

struct NlsResult {
    Eigen::VectorXd theta;
    Eigen::MatrixXd covariance;  // sigma^2 (J^T J)^-1, sigma^2 from the residuals
    double rms = 0.0;
    bool ok = false;
    std::string problem;  // why not ok: too few points, a direction the data does not tell
};

/// Gauss-Newton with a numerical Jacobian (central differences of `step` per parameter) and
/// Levenberg damping where a full step does not lower the sum of squares.
NlsResult gauss_newton(const Residuals& residuals, Eigen::VectorXd theta0,
                       const Eigen::VectorXd& step, const Project& project = {},
                       int max_iterations = 60);

/// The trailing mean over `window` samples (the first ones over what there is).
std::vector<double> moving_mean(std::span<const double> x, std::size_t window);

/// The pump's ripple: the strongest line between `min_hz` and `max_hz` of the detrended signal.
struct RippleFit {
    Estimate hz;
    double amplitude = 0.0;  // of the line, in the signal's units
    double noise_sd = 0.0;   // what is left once the line is taken out
};
RippleFit fit_ripple(std::span<const double> x, double dt_s, double min_hz, double max_hz);

/// The response of the pressure (as sqrt(p), nearly linear in the valve angle through (20)) to
/// a pulse: the valve turns at a constant speed for `pulse_s` from `t_start_s`; the return sees
/// it `delay_s` later (5); the node's pressure follows through the accumulator (8)-(10) against
/// the outflow, of which the nozzles' share (13) flows through the hose's second-order section
/// (6)-(7) and so feels the node's pressure only through it, as the transducer does. The model
/// is passed through the same trailing mean as the data (which removes the ripple).
struct PulseResponse {
    Estimate level_before;  // sqrt(bar)
    Estimate level_after;   // sqrt(bar): where the hold settles
    Estimate delay_s;
    Estimate lag_s;  // the accumulator's, 2 p C(p) / K_p, at level_before
    double hose_hz = 0.0, hose_damping = 0.0;
    double rms = 0.0;
};
/// The static map (20) in sqrt(bar), `s(x) = a (x - x0) / (x + g)`, for the shape of a pulse's
/// ramp: the valve's angle runs at a constant rate, and on a long pulse across a curved part of
/// the map the pressure's ramp is not straight (a = 0: a straight ramp in sqrt(bar)).
struct MapShape {
    double a = 0.0, x0 = 0.0, g = 0.0;
};

/// The hose's second-order section (6)-(7), where it is known: a property of the circuit, not of
/// a pulse. Each pulse's own fit of it trades its frequency and damping against the delay on a
/// noisy record (docs/CALIBRATE.md); hz = 0: fitted with each pulse.
struct HoseSection {
    double hz = 0.0, damping = 0.0;
};

/// `s` is sqrt of the pressure's trailing mean of `window` samples (bar), from sample 0 at time
/// 0, sampled every `dt_s`; the pulse runs from `t_start_s` for `pulse_s`. `alpha_sqrt_bar` is
/// (20)'s alpha in sqrt(bar): the nozzles take sqrt(p) / alpha of the pump's flow (0: leave the
/// hose out of the flow balance). `start`, if given, is where the fit starts. `ripple_hz` > 0
/// carries the pump's ripple (12) at that frequency through the node (with the relief valve),
/// the pump's shaft at `pump_phase_rad` at sample 0 (its flow |sin(pi ripple_hz t + phase)|):
/// the levels are then those of the pump's mean flow, not the held means, and the lag is at
/// the level before of that model. On a small gas charge the steady-flow model's lag and delay
/// depend on where in the ripple the valve moved (docs/CALIBRATE.md); this one's do not. With
/// `shape`, the ramp runs straight in the valve's angle through (20) from the level before to
/// the level after. With `hose`, the hose's section is that one.
PulseResponse fit_pulse_response(std::span<const double> s, double dt_s, std::size_t window,
                                 double t_start_s, double pulse_s, double alpha_sqrt_bar = 0.0,
                                 const PulseResponse* start = nullptr, double ripple_hz = 0.0,
                                 double pump_phase_rad = 0.0, const MapShape& shape = {},
                                 const HoseSection& hose = {});

/// How the accumulator's time constant changes with the pressure, relative: 2 p C(p) against the
/// outflow's conductance (8)-(10), C of a gas charge at 0 bar gauge, in arbitrary units.
double accumulator_lag_factor(double p_bar);

/// The model of fit_pulse_response before filtering: the transducer's pressure in bar, `n`
/// samples (for tests and plots); `ripple_hz` > 0 with the pump's ripple at `pump_phase_rad`.
std::vector<double> pulse_model(std::size_t n, double dt_s, double level_before,
                                double slope_per_s, double t_start_s, double pulse_s,
                                double delay_s, double lag_s, double hose_hz, double hose_damping,
                                double alpha_sqrt_bar = 0.0, double ripple_hz = 0.0,
                                double pump_phase_rad = 0.0);

}  // namespace sprayd::calibrate

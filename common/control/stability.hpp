// Stability analysis of the paper's controller on the reduced model (sections V-VII).
//
// In sliding mode the observer error obeys e'(t) = -E e(t - h) (24); these functions bound E
// for delays up to h_max and locate the dominant root of its characteristic equation.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <optional>

namespace sprayd::control {

/// Theorem 2 (35): stable for every constant delay h <= h_max iff E < pi / (2 h_max).
double e_max_theorem2(double h_max_s);

/// Comment 4 (34): the LMI (31) has a solution iff E < 1 / h_max.
double e_max_lmi_analytic(double h_max_s);

/// Theorem 4 (47): the bound with dead-zone uncertainty Delta_max,
/// pi (c1 - c0) / (2 h_max (c1 - c0 + Delta_max)). With Delta_max = 0 it is Theorem 2's bound.
/// Requires 0 <= Delta_max <= c1 - c0 (42); nullopt otherwise.
std::optional<double> e_max_theorem4(double h_max_s, double c0_v, double c1_v, double delta_max_v);

/// The matrix of LMI (31) for given W, S, epsilon and h_max.
Eigen::Matrix3d lmi31_matrix(double W, double S, double epsilon, double h_max_s);
/// Its largest eigenvalue: the LMI holds (the matrix is negative definite) iff this is < 0.
double lmi31_max_eigenvalue(double W, double S, double epsilon, double h_max_s);

/// Searches epsilon > 0 (with S = 1, W = E S: the matrix is homogeneous in (W, S)) for a point
/// where (31) holds: the numeric counterpart of (34).
struct LmiSearch {
    bool feasible = false;
    double epsilon = 0.0;         // the best epsilon found
    double max_eigenvalue = 0.0;  // at that epsilon
};
LmiSearch lmi31_feasible(double E, double h_max_s);

/// Principal branch (k = 0) or any other branch k of the Lambert W function on complex numbers:
/// w e^w = z. Halley's iteration from the Corless et al. initial guesses.
std::complex<double> lambert_w(std::complex<double> z, int branch = 0);

/// The root of s = -E e^(-s h) with the largest real part: s = W0(-E h) / h. Its real part is
/// the decay rate of (24) (negative: stable). Requires h > 0.
std::complex<double> dominant_root(double E, double h_s);

/// The observer gain that makes (24) decay fastest for a delay h: E h = 1/e, where the two
/// dominant roots meet at s = -1/h.
double fastest_decay_gain(double h_s);

}  // namespace sprayd::control

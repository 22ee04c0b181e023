#include "control/stability.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>

namespace sprayd::control {

double e_max_theorem2(double h_max_s) {
    return std::numbers::pi / (2.0 * h_max_s);
}

double e_max_lmi_analytic(double h_max_s) {
    return 1.0 / h_max_s;
}

std::optional<double> e_max_theorem4(double h_max_s, double c0_v, double c1_v, double delta_max_v) {
    const double gap = c1_v - c0_v;
    if (delta_max_v < 0.0 || gap < 0.0 || delta_max_v > gap) return std::nullopt;  // (42)
    if (delta_max_v == 0.0) return e_max_theorem2(h_max_s);
    return std::numbers::pi * gap / (2.0 * h_max_s * (gap + delta_max_v));  // (47)
}

Eigen::Matrix3d lmi31_matrix(double W, double S, double epsilon, double h_max_s) {
    Eigen::Matrix3d m;
    m << -2.0 * W / h_max_s, -epsilon * W, -W,  //
        -epsilon * W, -epsilon * S, 0.0,        //
        -W, 0.0, -epsilon * S;                  // (31)
    return m;
}

double lmi31_max_eigenvalue(double W, double S, double epsilon, double h_max_s) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(lmi31_matrix(W, S, epsilon, h_max_s),
                                                      Eigen::EigenvaluesOnly);
    return es.eigenvalues().maxCoeff();
}

LmiSearch lmi31_feasible(double E, double h_max_s) {
    // epsilon over 1e-4 .. 1e4, log spaced. The sign of the largest eigenvalue decides; for
    // choosing the best point, eigenvalues are compared relative to the matrix's size.
    LmiSearch best;
    double best_score = std::numeric_limits<double>::infinity();
    constexpr int kPoints = 4000;
    for (int k = 0; k <= kPoints; ++k) {
        const double eps = std::pow(10.0, -4.0 + 8.0 * k / kPoints);
        const double ev = lmi31_max_eigenvalue(E, 1.0, eps, h_max_s);
        const double score = ev / (1.0 + eps + 2.0 * E / h_max_s);
        if (score < best_score) {
            best_score = score;
            best.epsilon = eps;
            best.max_eigenvalue = ev;
        }
    }
    best.feasible = best.max_eigenvalue < 0.0;
    return best;
}

std::complex<double> lambert_w(std::complex<double> z, int branch) {
    using C = std::complex<double>;
    const double e = std::numbers::e;
    C w;
    const C twopik(0.0, 2.0 * std::numbers::pi * branch);
    const C p = std::sqrt(2.0 * (e * z + 1.0));
    if (branch == 0 && std::abs(z + 1.0 / e) < 0.3) {
        w = -1.0 + p - p * p / 3.0 + 11.0 / 72.0 * p * p * p;  // series at the branch point
    } else if (branch == 0 && std::abs(z) < 0.5) {
        w = z * (1.0 - z);
    } else if (branch == 0 && std::abs(z - 1.0) < 1.5) {
        w = std::log(1.0 + z);  // where log(log z) of the asymptote is singular (z near 1)
    } else {
        const C l1 = std::log(z) + twopik;
        w = l1 - std::log(l1);  // asymptotic
    }
    for (int it = 0; it < 100; ++it) {
        const C ew = std::exp(w);
        const C f = w * ew - z;
        const C wp1 = w + 1.0;
        if (std::abs(wp1) < 1e-300) break;
        const C step = f / (ew * wp1 - (w + 2.0) * f / (2.0 * wp1));  // Halley
        w -= step;
        if (std::abs(step) <= 1e-15 * (1.0 + std::abs(w))) break;
    }
    return w;
}

std::complex<double> dominant_root(double E, double h_s) {
    std::complex<double> s = lambert_w({-E * h_s, 0.0}, 0) / h_s;
    // W0 of a negative real argument below -1/e returns the upper root; report it with Im >= 0.
    if (s.imag() < 0.0) s = std::conj(s);
    return s;
}

double fastest_decay_gain(double h_s) {
    return 1.0 / (std::numbers::e * h_s);
}

}  // namespace sprayd::control

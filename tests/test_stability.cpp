// Sections V-VII: the bounds on E and the roots of s = -E exp(-s h).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

#include "control/stability.hpp"

using namespace sprayd::control;
using C = std::complex<double>;

namespace {
C residual(C s, double E, double h) {
    return s + E * std::exp(-s * h);
}

// Newton on g(s) = s + E e^(-sh) from many starting points: an independent way to find roots.
double largest_real_part_by_newton(double E, double h) {
    double best = -1e300;
    for (double re = -30; re <= 10; re += 2.5) {
        for (double im = 0; im <= 60; im += 2.5) {
            C s(re, im);
            for (int k = 0; k < 200; ++k) {
                const C g = residual(s, E, h);
                const C dg = 1.0 - E * h * std::exp(-s * h);
                s -= g / dg;
                if (std::abs(g) < 1e-13) break;
            }
            if (std::abs(residual(s, E, h)) < 1e-9) best = std::max(best, s.real());
        }
    }
    return best;
}
}  // namespace

TEST(Stability, Theorem2Bound) {
    EXPECT_NEAR(e_max_theorem2(0.2), 7.854, 5e-4);  // section VIII: 7.85
    EXPECT_NEAR(e_max_theorem2(0.2), std::numbers::pi / 0.4, 1e-12);
}

TEST(Stability, LmiAnalyticBound) {
    EXPECT_DOUBLE_EQ(e_max_lmi_analytic(0.2), 5.0);
}

TEST(Stability, NumericLmiAgreesWithAnalyticBound) {
    for (double h : {0.1, 0.15, 0.2, 0.23}) {
        const double b = e_max_lmi_analytic(h);
        EXPECT_TRUE(lmi31_feasible(0.98 * b, h).feasible) << h;
        EXPECT_TRUE(lmi31_feasible(0.5 * b, h).feasible) << h;
        EXPECT_FALSE(lmi31_feasible(1.02 * b, h).feasible) << h;
        if (h >= 0.15) {
            EXPECT_FALSE(lmi31_feasible(7.0, h).feasible) << h;  // 7 > 1/h
        }
    }
    // The matrix itself: negative definite at W = E S, epsilon = 1 just inside the bound.
    EXPECT_LT(lmi31_max_eigenvalue(4.9, 1.0, 1.0, 0.2), 0.0);
    EXPECT_GT(lmi31_max_eigenvalue(5.1, 1.0, 1.0, 0.2), 0.0);
}

TEST(Stability, Theorem4) {
    // pi (c1 - c0) / (2 h (c1 - c0 + D)) = pi 0.72 / (0.4 * 1.08)
    EXPECT_NEAR(*e_max_theorem4(0.2, 2.0, 2.72, 0.36), std::numbers::pi * 0.72 / 0.432, 1e-12);
    EXPECT_NEAR(*e_max_theorem4(0.2, 2.0, 2.72, 0.0), e_max_theorem2(0.2), 1e-12);
    EXPECT_FALSE(e_max_theorem4(0.2, 2.72, 2.72, 0.1).has_value());  // (42) violated
    EXPECT_FALSE(e_max_theorem4(0.2, 3.0, 2.72, 0.0).has_value());   // c0 > c1
}

TEST(Stability, LambertWSatisfiesItsEquation) {
    for (C z : {C(1.0, 0), C(-0.2, 0), C(-1.4, 0), C(-5.0, 0), C(2.0, 3.0), C(-0.3678, 0)}) {
        for (int k : {0, -1, 1, 2}) {
            const C w = lambert_w(z, k);
            EXPECT_LT(std::abs(w * std::exp(w) - z), 1e-12 * (1 + std::abs(z))) << z << " k=" << k;
        }
    }
    EXPECT_NEAR(lambert_w(C(1.0, 0)).real(), 0.5671432904097838, 1e-14);  // omega constant
    EXPECT_NEAR(lambert_w(C(-1.0 / std::numbers::e, 0)).real(), -1.0, 1e-6);
}

TEST(Stability, DominantRootForE7H02) {
    const C s = dominant_root(7.0, 0.2);
    EXPECT_LT(std::abs(residual(s, 7.0, 0.2)), 1e-12);                   // substituted back
    EXPECT_NEAR(s.real(), largest_real_part_by_newton(7.0, 0.2), 1e-9);  // none further right
    EXPECT_LT(s.real(), 0.0);
    EXPECT_NEAR(s.real(), -0.4085, 1e-4);
    EXPECT_NEAR(s.imag(), 7.5849, 1e-4);
}

TEST(Stability, E7IsUnstableForH023) {
    const C s = dominant_root(7.0, 0.23);
    EXPECT_LT(std::abs(residual(s, 7.0, 0.23)), 1e-12);
    EXPECT_GT(s.real(), 0.0);
    EXPECT_NEAR(s.real(), largest_real_part_by_newton(7.0, 0.23), 1e-9);
}

TEST(Stability, MarginalAtTheorem2Bound) {
    const double h = 0.2, E = e_max_theorem2(h);
    const C s = dominant_root(E, h);
    EXPECT_NEAR(s.real(), 0.0, 1e-9);
    EXPECT_NEAR(s.imag(), std::numbers::pi / (2 * h), 1e-9);  // (52)
}

TEST(Stability, FastestDecayAtEhOneOverE) {
    const double h = 0.23, e_best = fastest_decay_gain(h);
    EXPECT_NEAR(dominant_root(e_best, h).real(), -1.0 / h, 1e-5);
    for (double E = 0.2; E < 6.0; E += 0.05)
        EXPECT_GE(dominant_root(E, h).real(), -1.0 / h - 1e-5) << E;
}

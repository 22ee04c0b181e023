// The physical parameters reproduce Table II through the quasi-steady state (15)-(20).
#include <gtest/gtest.h>

#include <cmath>

#include "model/plant_params.hpp"

using namespace sprayd::model;

TEST(PlantParams, ReduceToTableII) {
    const PlantParams p;
    const ReducedParams r = reduce(p, p.nozzle.count);
    const ReducedParams t2;  // Table II as printed
    EXPECT_NEAR(r.km_deg_per_vs, 1.71, 1.71e-6);
    EXPECT_NEAR(r.c0_v, 2.72, 1e-9);
    EXPECT_NEAR(r.c1_v, 2.72, 1e-9);
    EXPECT_NEAR(r.alpha, 1.59e3, 1.59e3 * 1e-6);
    EXPECT_NEAR(r.beta, -1.04e5, 1.04e5 * 1e-6);
    EXPECT_NEAR(r.gamma_deg, -53.9, 53.9 * 1e-6);
    EXPECT_DOUBLE_EQ(t2.alpha, 1.59e3);
    // u_d = m1 + K_m c1 = 6.84 deg/s with m1 = 2.1888 deg/s.
    EXPECT_NEAR(2.1888 + r.km_deg_per_vs * r.c1_v, 6.84, 1e-4);
}

TEST(PlantParams, FewerNozzlesRaiseAlpha) {
    // alpha = R_n K_p: half the nozzles double R_n, so the static map moves.
    const PlantParams p;
    const ReducedParams all = reduce(p, 48), half = reduce(p, 24);
    EXPECT_NEAR(half.alpha / all.alpha, 2.0, 1e-12);
}

TEST(PlantParams, NozzleResistanceFromCatalogue) {
    // One 04 flat fan: 1.58 L/min at 3 bar, so sqrt(3e5) = R_1 * 1.58/60000.
    NozzleParams n;
    const double r1 = nozzle_resistance(n, 1);
    EXPECT_NEAR(std::sqrt(3e5) / r1 * 60000.0, 1.58, 1e-12);
    EXPECT_NEAR(nozzle_resistance(n, 48), r1 / 48.0, 1e-6);
}

TEST(PlantParams, PerturbScalesKmAndDeadZone) {
    const PlantParams p;
    const PlantParams q = perturbed(p, 1.3, 0.7);
    const ReducedParams r = reduce(q, 48);
    EXPECT_NEAR(r.km_deg_per_vs, 1.71 * 1.3, 1e-6);
    EXPECT_NEAR(r.c0_v, 2.72 * 0.7, 1e-9);
    EXPECT_NEAR(r.alpha, 1.59e3, 1e-3);  // the hydraulics are untouched
}

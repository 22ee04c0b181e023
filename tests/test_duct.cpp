#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "model/duct.hpp"

using namespace sprayd::model;

TEST(Duct, UnitDcGainAndStableForEveryOrder) {
    for (int n = 1; n <= kMaxDuctOrder; ++n) {
        DuctParams p;
        p.order = n;
        const StateSpace ss = make_duct(p);
        EXPECT_EQ(ss.order(), n);
        EXPECT_NEAR(ss.dc_gain(), 1.0, 1e-12) << "order " << n;
        Eigen::MatrixXd a = ss.A;
        Eigen::EigenSolver<Eigen::MatrixXd> es(a);
        for (int i = 0; i < n; ++i)
            EXPECT_LT(es.eigenvalues()(i).real(), 0.0);
    }
}

TEST(Duct, SecondOrderPoles) {
    DuctParams p;  // order 2, 9 Hz, damping 0.5
    const StateSpace ss = make_duct(p);
    Eigen::MatrixXd a = ss.A;
    Eigen::EigenSolver<Eigen::MatrixXd> es(a);
    const double wn = 2.0 * 3.14159265358979 * 9.0;
    EXPECT_NEAR(std::abs(es.eigenvalues()(0)), wn, 1e-6);
    EXPECT_NEAR(-es.eigenvalues()(0).real() / wn, 0.5, 1e-9);
}

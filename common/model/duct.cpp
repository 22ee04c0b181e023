#include "model/duct.hpp"

#include <Eigen/LU>
#include <numbers>

namespace sprayd::model {

StateSpace make_duct(const DuctParams& p) {
    const int n = p.order;
    const double w = 2.0 * std::numbers::pi * p.natural_hz;
    const double z = p.damping;
    StateSpace ss;
    ss.A = DuctMatrix::Zero(n, n);
    ss.B = DuctVector::Zero(n);
    ss.C = DuctRow::Zero(n);
    ss.D = 0.0;

    int k = 0;          // first state of the current section
    int in_state = -1;  // state feeding this section (-1: the input x3)
    auto feed = [&](int row, double gain) {
        if (in_state < 0)
            ss.B(row) += gain;
        else
            ss.A(row, in_state) += gain;
    };
    if (n % 2 == 1) {
        // z' = w (in - z)
        ss.A(k, k) = -w;
        feed(k, w);
        in_state = k;
        k += 1;
    }
    while (k < n) {
        // z' = v ;  v' = w^2 (in - z) - 2 zeta w v
        ss.A(k, k + 1) = 1.0;
        ss.A(k + 1, k) = -w * w;
        ss.A(k + 1, k + 1) = -2.0 * z * w;
        feed(k + 1, w * w);
        in_state = k;
        k += 2;
    }
    ss.C(in_state) = 1.0;
    return ss;
}

double StateSpace::dc_gain() const {
    const DuctVector x = steady_state(1.0);
    return (C * x)(0) + D;
}

DuctVector StateSpace::steady_state(double x3) const {
    DuctVector rhs = -B * x3;
    return A.partialPivLu().solve(rhs);
}

}  // namespace sprayd::model

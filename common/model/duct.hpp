// The flexible duct (6)-(7) as a linear state-space block of configurable order.
#pragma once

#include <Eigen/Core>

#include "model/plant_params.hpp"

namespace sprayd::model {

// Fixed maximum sizes: the matrices live inline, so stepping the duct never allocates.
using DuctMatrix =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDuctOrder, kMaxDuctOrder>;
using DuctVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDuctOrder, 1>;
using DuctRow = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxDuctOrder>;

struct StateSpace {
    DuctMatrix A;  // A_l
    DuctVector B;  // B_l
    DuctRow C;     // C_l
    double D = 0;  // D_l

    int order() const { return static_cast<int>(A.rows()); }
    /// D - C A^-1 B: the steady-state ratio y/x3 (Table I's square-rooted term).
    double dc_gain() const;
    /// The state that holds when the input has been `x3` for ever: -A^-1 B x3.
    DuctVector steady_state(double x3) const;
};

/// A cascade of second-order sections (natural frequency, damping), with one first-order section
/// first when the order is odd; each section has unit DC gain.
StateSpace make_duct(const DuctParams& p);

}  // namespace sprayd::model

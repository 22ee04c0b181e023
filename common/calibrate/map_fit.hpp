// The map fit of the commissioning sequence (docs/CALIBRATE.md): every steady point of the record
// at the angle the moves before it reached (16), through (20), one Gauss-Newton fit of K_m and c0
// per direction and alpha, beta, gamma, started from a few K_m so that a valve far from [design]
// does not end in another minimum, refused when it does not explain the points.
#pragma once

#include <cstddef>
#include <vector>

#include "calibrate/fit.hpp"
#include "calibrate/sequence.hpp"
#include "model/plant_params.hpp"

namespace sprayd::calibrate {

/// One steady level of sqrt(pressure) and the moves that put the valve there.
struct SteadyPoint {
    double s = 0.0;  // sqrt(bar), steady
    double sd = 0.0;
    int segment = 0;             // 0: before the angle reference, 1: after it
    std::size_t moves_upto = 0;  // the angle sums the moves [segment start, moves_upto)
    // The held mean against (20)'s steady-flow level there, with the pump's ripple
    // (ripple_mean.hpp): the fit compares s with (20) times this.
    double ripple_ratio = 1.0;
};

struct MapFit {
    bool reference = false;   // the angle reference ran: K_m closing is fitted, not [design]'s
    // theta: x0, a, gamma, K_open, c0_close, c0_open [, K_close], then ln(hi - c1) of the
    // closing and the opening breakaway (hi the top of the bisection's bracket; 0 where the
    // bracket is not fitted)
    NlsResult fit;
    double x_zero_deg = 0.0;  // where the return opens (-beta/alpha of [design])
    double chi2_per_dof = 0.0;
    double c1_v[2] = {0.0, 0.0};  // the breakaway voltages the fit carried: closing, opening
};

/// The fit of `points` (SteadyPoint::moves_upto indexes rec.moves). The breakaway voltages are
/// fitted within the record's bisection brackets (`Record::c1_bracket_close`, `_open`), whose
/// middles also bound c0 from above.
MapFit fit_map(const Record& rec, const std::vector<SteadyPoint>& points, bool reference,
               std::size_t stop_index, const model::ReducedParams& design);

}  // namespace sprayd::calibrate

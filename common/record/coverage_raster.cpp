#include "record/coverage_raster.hpp"

#include <algorithm>
#include <cmath>

namespace sprayd::record {

namespace {
bool inside(const Ring& r, double x, double y) {  // even-odd crossings
    bool in = false;
    for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++) {
        const Xy& a = r[i];
        const Xy& b = r[j];
        if ((a.y_m > y) != (b.y_m > y) &&
            x < (b.x_m - a.x_m) * (y - a.y_m) / (b.y_m - a.y_m) + a.x_m)
            in = !in;
    }
    return in;
}
int floor_div(int a, int b) {
    return a >= 0 ? a / b : -((-a + b - 1) / b);
}
}  // namespace

CoverageRaster::CoverageRaster(int max_cells, double cell_m)
    : max_cells_(std::max(max_cells, 8)), cell_m_(cell_m) {}

void CoverageRaster::clear() {
    i0_ = j0_ = 0;
    i1_ = j1_ = -1;
    cells_.clear();
}

bool CoverageRaster::at(int col, int row) const {
    if (col < 0 || row < 0 || col >= cols() || row >= rows()) return false;
    return cells_[index(i0_ + col, j0_ + row)] != 0;
}

std::int64_t CoverageRaster::sprayed_cells() const {
    return std::count(cells_.begin(), cells_.end(), std::uint8_t{1});
}

void CoverageRaster::coarsen() {
    const int ni0 = floor_div(i0_, 2), nj0 = floor_div(j0_, 2);
    const int ni1 = floor_div(i1_, 2), nj1 = floor_div(j1_, 2);
    std::vector<std::uint8_t> out(static_cast<std::size_t>(ni1 - ni0 + 1) *
                                  static_cast<std::size_t>(nj1 - nj0 + 1));
    for (int j = j0_; j <= j1_; ++j)
        for (int i = i0_; i <= i1_; ++i)
            if (cells_[index(i, j)] != 0)
                out[static_cast<std::size_t>(floor_div(j, 2) - nj0) *
                        static_cast<std::size_t>(ni1 - ni0 + 1) +
                    static_cast<std::size_t>(floor_div(i, 2) - ni0)] = 1;
    cells_ = std::move(out);
    i0_ = ni0;
    j0_ = nj0;
    i1_ = ni1;
    j1_ = nj1;
    cell_m_ *= 2.0;
}

void CoverageRaster::cover(int i0, int j0, int i1, int j1) {
    if (!empty() && i0 >= i0_ && j0 >= j0_ && i1 <= i1_ && j1 <= j1_) return;
    // Grown with a margin, so that a sprayer driving on copies the picture now and then only.
    const int margin = max_cells_ / 16;
    const int ni0 = empty() ? i0 - margin : std::min(i0_, i0 - margin);
    const int nj0 = empty() ? j0 - margin : std::min(j0_, j0 - margin);
    const int ni1 = empty() ? i1 + margin : std::max(i1_, i1 + margin);
    const int nj1 = empty() ? j1 + margin : std::max(j1_, j1 + margin);
    std::vector<std::uint8_t> out(static_cast<std::size_t>(ni1 - ni0 + 1) *
                                  static_cast<std::size_t>(nj1 - nj0 + 1));
    for (int j = j0_; j <= j1_; ++j)
        for (int i = i0_; i <= i1_; ++i)
            out[static_cast<std::size_t>(j - nj0) * static_cast<std::size_t>(ni1 - ni0 + 1) +
                static_cast<std::size_t>(i - ni0)] = cells_[index(i, j)];
    cells_ = std::move(out);
    i0_ = ni0;
    j0_ = nj0;
    i1_ = ni1;
    j1_ = nj1;
}

void CoverageRaster::add(const Ring& ring) {
    if (ring.size() < 3) return;
    double x0 = ring[0].x_m, x1 = x0, y0 = ring[0].y_m, y1 = y0;
    for (const Xy& c : ring) {
        x0 = std::min(x0, c.x_m);
        x1 = std::max(x1, c.x_m);
        y0 = std::min(y0, c.y_m);
        y1 = std::max(y1, c.y_m);
    }
    auto cells = [&](int& a0, int& b0, int& a1, int& b1) {
        a0 = static_cast<int>(std::floor(x0 / cell_m_));
        b0 = static_cast<int>(std::floor(y0 / cell_m_));
        a1 = static_cast<int>(std::floor(x1 / cell_m_));
        b1 = static_cast<int>(std::floor(y1 / cell_m_));
    };
    int a0 = 0, b0 = 0, a1 = 0, b1 = 0;
    cells(a0, b0, a1, b1);
    // Too wide for the picture with the cells so far: bigger cells.
    auto too_wide = [&] {
        const int wi = (empty() ? a1 : std::max(a1, i1_)) - (empty() ? a0 : std::min(a0, i0_));
        const int wj = (empty() ? b1 : std::max(b1, j1_)) - (empty() ? b0 : std::min(b0, j0_));
        return std::max(wi, wj) + 1 > max_cells_ * 7 / 8;
    };
    while (too_wide()) {
        if (empty())
            cell_m_ *= 2.0;
        else
            coarsen();
        cells(a0, b0, a1, b1);
    }
    cover(a0, b0, a1, b1);
    for (int j = b0; j <= b1; ++j)
        for (int i = a0; i <= a1; ++i)
            if (inside(ring, (i + 0.5) * cell_m_, (j + 0.5) * cell_m_)) cell(i, j) = 1;
}

}  // namespace sprayd::record

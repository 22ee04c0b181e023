// A coarse picture of a job's coverage for a screen (spraytop's field view, docs/RECORD.md):
// square cells of the job's plane, each sprayed or not, at most `max_cells` across either way.
// The cells start at `cell_m`; when the job outgrows the picture, they double in size (four
// become one) so that its size stays bounded however long the job. Pure code.
#pragma once

#include <cstdint>
#include <vector>

#include "record/coverage.hpp"

namespace sprayd::record {

class CoverageRaster {
  public:
    explicit CoverageRaster(int max_cells = 256, double cell_m = 0.5);

    /// Marks the cells whose centre lies inside `ring`.
    void add(const Ring& ring);
    void clear();

    double cell_m() const { return cell_m_; }
    /// The picture's extent in cells; column 0 is the west edge, row 0 the south edge.
    int cols() const { return empty() ? 0 : i1_ - i0_ + 1; }
    int rows() const { return empty() ? 0 : j1_ - j0_ + 1; }
    bool empty() const { return i1_ < i0_; }
    /// The south-west corner of cell (0, 0) in the plane, m.
    Xy origin() const { return {i0_ * cell_m_, j0_ * cell_m_}; }
    bool at(int col, int row) const;
    std::int64_t sprayed_cells() const;

  private:
    void cover(int i0, int j0, int i1, int j1);  // grows the extent to hold these cells
    void coarsen();
    std::uint8_t& cell(int i, int j) { return cells_[index(i, j)]; }
    std::size_t index(int i, int j) const {
        return static_cast<std::size_t>(j - j0_) * static_cast<std::size_t>(i1_ - i0_ + 1) +
               static_cast<std::size_t>(i - i0_);
    }

    int max_cells_;
    double cell_m_;
    int i0_ = 0, j0_ = 0, i1_ = -1, j1_ = -1;  // the extent in cell indices (inclusive)
    std::vector<std::uint8_t> cells_;          // row by row from the south, 1 sprayed
};

}  // namespace sprayd::record

// Coverage: the ground the open sections sweep as the sprayer moves, the area sprayed, the
// area sprayed twice or more (overlap) and the unsprayed area left inside the field, in the
// local metric plane (docs/RECORD.md). Pure code: fed poses, it keeps the union of the strips
// (Clipper's set operations on integer coordinates) in square tiles, so that each step works on
// a few small polygons however long the job.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "record/boom_geometry.hpp"
#include "record/geo.hpp"

namespace sprayd::record {

struct Pose {
    Xy at;                     // the antenna
    double heading_deg = 0.0;  // clockwise from north
};

/// The heading at `at`: the receiver's track where it gives one, else the direction of the move
/// from `last`; a move under 5 cm keeps `heading_deg` (a heading from it would be noise).
double heading_at(const Xy& at, const std::optional<double>& track_deg,
                  const std::optional<Pose>& last, double heading_deg);

/// A simple polygon's corners in order (not repeated at the end), either orientation.
using Ring = std::vector<Xy>;

/// The ground the stretch of boom from `from_m` to `to_m` (right of the centre) covers moving
/// from `a` to `b`: one quadrilateral, or two triangles when the boom line turns about a
/// point inside that stretch (the inner end of a tight turn going backwards).
std::vector<Ring> sweep(const BoomGeometry& g, const Pose& a, const Pose& b, double from_m,
                        double to_m);
/// The same for section `section` (from 0).
std::vector<Ring> sweep_section(const BoomGeometry& g, const Pose& a, const Pose& b, int section);

/// The area of a ring, m^2 (whatever its orientation).
double ring_area_m2(const Ring& r);

class Coverage {
  public:
    explicit Coverage(BoomGeometry g, double tile_m = 50.0);
    ~Coverage();
    Coverage(Coverage&&) noexcept;
    Coverage& operator=(Coverage&&) noexcept;

    /// The sprayer went from the last pose to `p` with `sections` open all the way (bit i =
    /// section i + 1; bits beyond the boom ignored). The first pose, and the first after
    /// lift(), only sets where the next strip starts.
    void move_to(const Pose& p, std::uint32_t sections);
    /// Nothing is known between the last pose and the next (the fix was lost): no strip.
    void lift();

    double sprayed_m2() const { return sprayed_m2_; }
    double overlap_m2() const { return overlap_m2_; }
    /// Ground inside the field (the convex hull of what was sprayed) that no section covered.
    double gaps_m2() const;
    /// The sum of every strip's area: sprayed + overlap when nothing is sprayed three times.
    double swept_m2() const { return swept_m2_; }
    const BoomGeometry& geometry() const { return g_; }
    /// Steps whose union is not |A| + |B| - |A n B| to within the rounding of its crossings.
    /// Counted so that it shows; none in the tests.
    std::uint64_t geometry_faults() const;

  private:
    struct Tiles;
    void add(const Ring& piece);

    BoomGeometry g_;
    std::unique_ptr<Tiles> tiles_;
    bool have_pose_ = false;
    Pose last_{};
    double sprayed_m2_ = 0.0, overlap_m2_ = 0.0, swept_m2_ = 0.0;
};

}  // namespace sprayd::record

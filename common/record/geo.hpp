// Positions on the WGS84 ellipsoid and a local metric plane around a job's first fix, in which
// the coverage is drawn and measured (docs/RECORD.md).
#pragma once

namespace sprayd::record {

struct LatLon {
    double lat_deg = 0.0, lon_deg = 0.0;
};

/// East and north of the projection's origin, m.
struct Xy {
    double x_m = 0.0, y_m = 0.0;
};

/// Equirectangular projection with the ellipsoid's radii of curvature at the origin: the
/// meridional radius M for north, the prime vertical N cos(lat) for east. Over a field (a few
/// km) the scale error grows with tan(lat) x the distance in latitude: 2e-4 at 1 km and 50 deg.
class LocalProjection {
  public:
    explicit LocalProjection(LatLon origin);
    Xy to_local(LatLon p) const;
    LatLon to_geo(Xy p) const;
    LatLon origin() const { return origin_; }
    double m_per_deg_lat() const { return m_per_deg_lat_; }
    double m_per_deg_lon() const { return m_per_deg_lon_; }

  private:
    LatLon origin_;
    double m_per_deg_lat_, m_per_deg_lon_;
};

/// A heading in degrees clockwise from north as a unit vector (east, north).
Xy heading_unit(double heading_deg);

}  // namespace sprayd::record

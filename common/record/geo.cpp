#include "record/geo.hpp"

#include <cmath>
#include <numbers>

namespace sprayd::record {

namespace {
constexpr double kWgs84A_m = 6378137.0;
constexpr double kWgs84E2 = 6.69437999014e-3;  // first eccentricity squared
constexpr double kRadPerDeg = std::numbers::pi / 180.0;
}  // namespace

LocalProjection::LocalProjection(LatLon origin) : origin_(origin) {
    const double s = std::sin(origin.lat_deg * kRadPerDeg);
    const double w = 1.0 - kWgs84E2 * s * s;
    const double meridional_m = kWgs84A_m * (1.0 - kWgs84E2) / (w * std::sqrt(w));
    const double prime_vertical_m = kWgs84A_m / std::sqrt(w);
    m_per_deg_lat_ = meridional_m * kRadPerDeg;
    m_per_deg_lon_ = prime_vertical_m * std::cos(origin.lat_deg * kRadPerDeg) * kRadPerDeg;
}

Xy LocalProjection::to_local(LatLon p) const {
    return {(p.lon_deg - origin_.lon_deg) * m_per_deg_lon_,
            (p.lat_deg - origin_.lat_deg) * m_per_deg_lat_};
}

LatLon LocalProjection::to_geo(Xy p) const {
    return {origin_.lat_deg + p.y_m / m_per_deg_lat_, origin_.lon_deg + p.x_m / m_per_deg_lon_};
}

Xy heading_unit(double heading_deg) {
    const double a = heading_deg * kRadPerDeg;
    return {std::sin(a), std::cos(a)};
}

}  // namespace sprayd::record

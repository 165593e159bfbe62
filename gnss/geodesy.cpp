#include "gnss/geodesy.hpp"

#include <cmath>

#include "core/angles.hpp"

namespace umbra::gnss {
namespace {
constexpr double kE2 = kWgs84F * (2.0 - kWgs84F);
}

Vec3 ecef_from_geodetic(const Geodetic& g) {
  const double lat = deg_to_rad(g.lat_deg), lon = deg_to_rad(g.lon_deg);
  const double n = kWgs84A / std::sqrt(1.0 - kE2 * std::sin(lat) * std::sin(lat));
  return {(n + g.height_m) * std::cos(lat) * std::cos(lon),
          (n + g.height_m) * std::cos(lat) * std::sin(lon),
          (n * (1.0 - kE2) + g.height_m) * std::sin(lat)};
}

Geodetic geodetic_from_ecef(const Vec3& p) {
  // Fixed-point iteration on latitude; converges to < 1e-12 rad in a few steps near the Earth.
  const double r = std::hypot(p.x(), p.y());
  double lat = std::atan2(p.z(), r * (1.0 - kE2));
  double height = 0.0;
  for (int i = 0; i < 10; ++i) {
    const double n = kWgs84A / std::sqrt(1.0 - kE2 * std::sin(lat) * std::sin(lat));
    height = r / std::cos(lat) - n;
    const double next = std::atan2(p.z(), r * (1.0 - kE2 * n / (n + height)));
    if (std::fabs(next - lat) < 1e-14) {
      lat = next;
      break;
    }
    lat = next;
  }
  return {rad_to_deg(lat), rad_to_deg(std::atan2(p.y(), p.x())), height};
}

Eigen::Matrix3d enu_rotation(const Geodetic& at) {
  const double lat = deg_to_rad(at.lat_deg), lon = deg_to_rad(at.lon_deg);
  Eigen::Matrix3d m;
  m << -std::sin(lon), std::cos(lon), 0.0,                                            // east
      -std::sin(lat) * std::cos(lon), -std::sin(lat) * std::sin(lon), std::cos(lat),  // north
      std::cos(lat) * std::cos(lon), std::cos(lat) * std::sin(lon), std::sin(lat);    // up
  return m;
}

AzEl azimuth_elevation(const Vec3& receiver, const Vec3& satellite) {
  const Vec3 enu = enu_rotation(geodetic_from_ecef(receiver)) * (satellite - receiver);
  double az = rad_to_deg(std::atan2(enu.x(), enu.y()));
  if (az < 0.0) az += 360.0;
  const double el = rad_to_deg(std::atan2(enu.z(), std::hypot(enu.x(), enu.y())));
  return {az, el};
}

}  // namespace umbra::gnss

#pragma once
// WGS84 geodetic <-> ECEF, local east-north-up frames and satellite azimuth/elevation.
// Azimuth clockwise from (geodetic) north, elevation above the local horizontal, degrees.
#include <Eigen/Core>

namespace umbra::gnss {

using Vec3 = Eigen::Vector3d;

inline constexpr double kWgs84A = 6378137.0;
inline constexpr double kWgs84F = 1.0 / 298.257223563;
inline constexpr double kSpeedOfLight = 299792458.0;
inline constexpr double kWgs84EarthRotation = 7.2921151467e-5;  // rad/s

struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double height_m = 0.0;  // above the ellipsoid
};

Vec3 ecef_from_geodetic(const Geodetic& g);
Geodetic geodetic_from_ecef(const Vec3& ecef);
// Rows: east, north, up unit vectors at the receiver.
Eigen::Matrix3d enu_rotation(const Geodetic& at);

struct AzEl {
  double az_deg = 0.0;  // [0, 360)
  double el_deg = 0.0;
};
AzEl azimuth_elevation(const Vec3& receiver_ecef, const Vec3& satellite_ecef);

}  // namespace umbra::gnss

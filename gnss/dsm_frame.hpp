#pragma once
// Receiver positions (ECEF, EPSG:4978) placed on a DSM: its projected CRS through PROJ (GDAL's
// OGR transformations, easting/northing order whatever the CRS's axis order).
#include <array>
#include <memory>

#include "gnss/geodesy.hpp"
#include "raster/gdal_io.hpp"

class OGRCoordinateTransformation;

namespace umbra::gnss {

class EcefToDsm {
 public:
  explicit EcefToDsm(const raster::RasterSource& dsm);
  ~EcefToDsm();
  std::array<double, 2> operator()(const Vec3& ecef) const;  // x, y in the DSM's CRS
  // A DSM point (x, y in its CRS, height taken as ellipsoidal) in ECEF.
  Vec3 to_ecef(double x, double y, double height) const;

 private:
  std::unique_ptr<OGRCoordinateTransformation> transform_, inverse_;
};

}  // namespace umbra::gnss

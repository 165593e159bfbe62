#include "gnss/dsm_frame.hpp"

#include <ogr_spatialref.h>

#include "core/error.hpp"

namespace umbra::gnss {

EcefToDsm::EcefToDsm(const raster::RasterSource& dsm) {
  if (dsm.georef().crs_wkt.empty())
    fail("{}: the DSM has no CRS, so ECEF receiver positions cannot be placed on it",
         dsm.path().string());
  OGRSpatialReference ecef, target;
  ecef.importFromEPSG(4978);
  target.importFromWkt(dsm.georef().crs_wkt.c_str());
  ecef.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  transform_.reset(OGRCreateCoordinateTransformation(&ecef, &target));
  inverse_.reset(OGRCreateCoordinateTransformation(&target, &ecef));
  if (!transform_ || !inverse_)
    fail("{}: no transformation from ECEF (EPSG:4978) to the DSM's CRS", dsm.path().string());
}

EcefToDsm::~EcefToDsm() = default;

std::array<double, 2> EcefToDsm::operator()(const Vec3& p) const {
  double x = p.x(), y = p.y(), z = p.z();
  if (!transform_->Transform(1, &x, &y, &z))
    fail("receiver ({:.3f}, {:.3f}, {:.3f}) cannot be transformed to the DSM's CRS", p.x(), p.y(),
         p.z());
  return {x, y};
}

Vec3 EcefToDsm::to_ecef(double x, double y, double height) const {
  double z = height;
  if (!inverse_->Transform(1, &x, &y, &z))
    fail("DSM point ({:.3f}, {:.3f}) cannot be transformed to ECEF", x, y);
  return {x, y, z};
}

}  // namespace umbra::gnss

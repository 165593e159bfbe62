#include "gnss/dsm_frame.hpp"

#include <ogr_spatialref.h>

#include "core/error.hpp"

namespace umbra::gnss {

EcefToDsm::EcefToDsm(const raster::RasterSource& dsm)
    : EcefToDsm(dsm.georef().crs_wkt, dsm.path().string()) {}

EcefToDsm::EcefToDsm(const std::string& crs_wkt, const std::string& source) {
  if (crs_wkt.empty())
    fail("{}: no CRS, so ECEF receiver positions cannot be placed on it", source);
  OGRSpatialReference ecef, target;
  ecef.importFromEPSG(4978);
  if (target.SetFromUserInput(crs_wkt.c_str()) != OGRERR_NONE)  // WKT, "EPSG:27700", PROJ
    fail("{}: unknown CRS '{}'", source, crs_wkt.substr(0, 60));
  ecef.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  transform_.reset(OGRCreateCoordinateTransformation(&ecef, &target));
  inverse_.reset(OGRCreateCoordinateTransformation(&target, &ecef));
  if (!transform_ || !inverse_)
    fail("{}: no transformation from ECEF (EPSG:4978) to its CRS", source);
}

EcefToDsm::~EcefToDsm() = default;

std::array<double, 2> EcefToDsm::operator()(const Vec3& p) const {
  const Vec3 q = from_ecef(p);
  return {q.x(), q.y()};
}

Vec3 EcefToDsm::from_ecef(const Vec3& p) const {
  double x = p.x(), y = p.y(), z = p.z();
  if (!transform_->Transform(1, &x, &y, &z))
    fail("receiver ({:.3f}, {:.3f}, {:.3f}) cannot be transformed to the DSM's CRS", p.x(), p.y(),
         p.z());
  return {x, y, z};
}

double EcefToDsm::grid_convergence_deg(double x, double y) const {
  // Step 100 m along grid north and read the step's true azimuth.
  const double az = azimuth_elevation(to_ecef(x, y, 0.0), to_ecef(x, y + 100.0, 0.0)).az_deg;
  return az > 180.0 ? az - 360.0 : az;
}

Vec3 EcefToDsm::to_ecef(double x, double y, double height) const {
  double z = height;
  if (!inverse_->Transform(1, &x, &y, &z))
    fail("DSM point ({:.3f}, {:.3f}) cannot be transformed to ECEF", x, y);
  return {x, y, z};
}

double dsm_grid_convergence_deg(const raster::RasterSource& dsm) {
  const raster::Georef& g = dsm.georef();
  return EcefToDsm(dsm).grid_convergence_deg(
      g.transform.origin_x + 0.5 * g.width * g.transform.cell_width_m,
      g.transform.origin_y - 0.5 * g.height * g.transform.cell_height_m);
}

std::vector<Vec3> map_receivers_to_ecef(const std::string& crs, const std::vector<Vec3>& enh) {
  const EcefToDsm frame(crs, "receiver_crs");
  std::vector<Vec3> ecef;
  ecef.reserve(enh.size());
  for (const Vec3& p : enh) ecef.push_back(frame.to_ecef(p.x(), p.y(), p.z()));
  return ecef;
}

std::vector<Observation> read_observations(const std::filesystem::path& path,
                                           ReceiverColumn* receivers,
                                           std::vector<TextColumn>* text_columns) {
  return read_observation_table(path, map_receivers_to_ecef, receivers, text_columns);
}

}  // namespace umbra::gnss

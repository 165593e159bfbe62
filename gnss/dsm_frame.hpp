#pragma once
// Receiver positions (ECEF, EPSG:4978) placed on a DSM: its projected CRS through PROJ (GDAL's
// OGR transformations, easting/northing order whatever the CRS's axis order).
#include <array>
#include <memory>
#include <string>

#include "gnss/geodesy.hpp"
#include "gnss/observation_binary.hpp"
#include "raster/gdal_io.hpp"

class OGRCoordinateTransformation;

namespace umbra::gnss {

class EcefToDsm {
 public:
  explicit EcefToDsm(const raster::RasterSource& dsm);
  // Any projected CRS: WKT (a vector layer's) or a code like "EPSG:27700"; `source` names the
  // file or flag in errors.
  EcefToDsm(const std::string& crs_wkt, const std::string& source);
  ~EcefToDsm();
  std::array<double, 2> operator()(const Vec3& ecef) const;  // x, y in the DSM's CRS
  // x, y and the ellipsoidal height.
  Vec3 from_ecef(const Vec3& ecef) const;
  // A DSM point (x, y in its CRS, height taken as ellipsoidal) in ECEF.
  Vec3 to_ecef(double x, double y, double height) const;
  // Grid convergence at (x, y): the azimuth of grid north, clockwise from true north, in
  // degrees. A true azimuth minus it is the azimuth in the grid (the SEM's).
  double grid_convergence_deg(double x, double y) const;

 private:
  std::unique_ptr<OGRCoordinateTransformation> transform_, inverse_;
};

// Converts the receivers of a table in a map CRS (rx_e,rx_n,rx_h) back to ECEF; every reader
// of observation tables passes it to read_observation_table.
std::vector<Vec3> map_receivers_to_ecef(const std::string& crs, const std::vector<Vec3>& enh);

// The observation table in either form and either receiver frame, receivers in ECEF.
// `receivers`, when given, gets the table's receiver column (empty without one).
std::vector<Observation> read_observations(const std::filesystem::path& path,
                                           ReceiverColumn* receivers = nullptr,
                                           std::vector<TextColumn>* text_columns = nullptr);

// The grid convergence at the DSM's centre (see EcefToDsm::grid_convergence_deg): one value
// serves a DSM tile, whose extent changes it by hundredths of a degree.
double dsm_grid_convergence_deg(const raster::RasterSource& dsm);

}  // namespace umbra::gnss

#pragma once
// The observation table placed in a map CRS (DESIGN.md's map-frame form), built in one place for
// every estimator that casts rays over a raster or footprints (visibility, sample-size metrics;
// next voxel maps, building heights, shadow matching, cuboids): columnar, one entry per
// observation, the receiver in the CRS, the satellite's azimuth turned to grid north once.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "gnss/observations.hpp"

namespace umbra::gnss {

struct MapObservations {
  std::string crs_wkt;
  // Per observation.
  std::vector<std::uint32_t> receiver;  // index into the distinct receiver positions below
  std::vector<double> grid_az_deg;      // clockwise from the CRS's grid north, [0, 360)
  std::vector<double> el_deg;
  std::vector<double> tan_el;
  std::vector<double> cn0_dbhz;  // NaN: missing, or received with no C/N0 recorded
  std::vector<std::uint8_t> received;
  std::vector<GpsSeconds> time;
  // Per distinct receiver position (a static receiver or a pause is one), in first-seen order.
  std::vector<double> x, y, z;          // easting, northing, ellipsoidal height in the CRS
  std::vector<double> convergence_deg;  // grid convergence applied to its observations

  std::size_t size() const { return receiver.size(); }
  std::size_t positions() const { return x.size(); }
  double receiver_x(std::size_t i) const { return x[receiver[i]]; }
  double receiver_y(std::size_t i) const { return y[receiver[i]]; }
  double receiver_z(std::size_t i) const { return z[receiver[i]]; }
};

// `crs_wkt`: a projected CRS (WKT or "EPSG:n"); `source` names it in errors. The grid
// convergence is computed at each distinct receiver position, unless `convergence_deg` fixes
// one value for all (a DSM tile's: its masks are in that grid).
MapObservations place_observations(std::span<const Observation> observations,
                                   const std::string& crs_wkt, const std::string& source,
                                   std::optional<double> convergence_deg = std::nullopt);

}  // namespace umbra::gnss

#include "gnss/visibility.hpp"

#include <ogr_spatialref.h>

#include <array>
#include <cmath>
#include <map>
#include <memory>

#include "core/error.hpp"
#include "raster/sem_points.hpp"

namespace umbra::gnss {
namespace {

// ECEF (EPSG:4978) -> the DSM's CRS, x/y in the CRS's easting/northing order.
class EcefToDsm {
 public:
  explicit EcefToDsm(const raster::RasterSource& dsm) {
    if (dsm.georef().crs_wkt.empty())
      fail("{}: the DSM has no CRS, so ECEF receiver positions cannot be placed on it",
           dsm.path().string());
    ecef_.importFromEPSG(4978);
    target_.importFromWkt(dsm.georef().crs_wkt.c_str());
    ecef_.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    target_.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    transform_.reset(OGRCreateCoordinateTransformation(&ecef_, &target_));
    if (!transform_)
      fail("{}: no transformation from ECEF (EPSG:4978) to the DSM's CRS", dsm.path().string());
  }
  std::array<double, 2> operator()(const Vec3& p) const {
    double x = p.x(), y = p.y(), z = p.z();
    if (!transform_->Transform(1, &x, &y, &z))
      fail("receiver ({:.3f}, {:.3f}, {:.3f}) cannot be transformed to the DSM's CRS", p.x(), p.y(),
           p.z());
    return {x, y};
  }

 private:
  OGRSpatialReference ecef_, target_;
  std::unique_ptr<OGRCoordinateTransformation> transform_;
};

}  // namespace

VisibilityResult predict_visibility(const raster::RasterSource& dsm,
                                    const std::vector<Observation>& observations,
                                    const kernels::SemSettings& settings,
                                    kernels::Backend& backend) {
  settings.validate();
  const EcefToDsm to_dsm(dsm);
  const raster::Georef& g = dsm.georef();
  const raster::Raster<float> heights = dsm.read_all();

  // Receivers that repeat (a static receiver, a pause) share one SEM.
  std::map<std::array<double, 3>, std::size_t> position_index;
  std::vector<std::array<double, 2>> xy;
  std::vector<std::size_t> of_observation(observations.size());
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Vec3& r = observations[i].receiver;
    auto [it, fresh] = position_index.try_emplace({r.x(), r.y(), r.z()}, xy.size());
    if (fresh) xy.push_back(to_dsm(r));
    of_observation[i] = it->second;
  }
  // SEMs of the positions on valid DSM cells.
  std::vector<raster::WorldPoint> points;
  std::vector<long> mask_of_position(xy.size(), -1);
  for (std::size_t p = 0; p < xy.size(); ++p) {
    const CellIndex c = g.transform.cell_at(xy[p][0], xy[p][1]);
    if (c.row < 0 || c.col < 0 || c.row >= g.height || c.col >= g.width) continue;
    if (std::isnan(heights.at(c.row, c.col))) continue;
    mask_of_position[p] = static_cast<long>(points.size());
    points.push_back({std::to_string(p), xy[p][0], xy[p][1]});
  }
  std::vector<raster::PointMask> masks;
  if (!points.empty()) masks = raster::sem_at_points(dsm, points, settings, backend);

  VisibilityResult result;
  result.positions = xy.size();
  const int azimuths = settings.azimuth_count();
  std::map<SatId, SatelliteVisibility> per_sat;
  result.rows.reserve(observations.size());
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    const std::size_t p = of_observation[i];
    VisibilityRow row{&o, xy[p][0], xy[p][1], NAN, Predicted::outside};
    if (mask_of_position[p] < 0) {
      ++result.outside;
      result.rows.push_back(row);
      continue;
    }
    const int a = static_cast<int>(std::lround(o.az_deg / settings.azimuth_step_deg)) % azimuths;
    row.mask_deg = masks[static_cast<std::size_t>(mask_of_position[p])].elevation_deg[a];
    row.predicted = o.el_deg > row.mask_deg ? Predicted::los : Predicted::blocked;
    result.rows.push_back(row);
    SatelliteVisibility& s = per_sat[o.sat];
    s.sat = o.sat;
    ++s.rows;
    const bool blocked = row.predicted == Predicted::blocked;
    s.below_mask += blocked;
    if (!o.missing()) {
      ++s.received;
      if (blocked) {
        ++s.received_below;
        s.cn0_sum_below += o.cn0_dbhz;
      } else {
        s.cn0_sum_above += o.cn0_dbhz;
      }
    }
  }
  for (const auto& [sat, s] : per_sat) result.satellites.push_back(s);
  return result;
}

}  // namespace umbra::gnss

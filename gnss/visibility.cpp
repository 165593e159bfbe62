#include "gnss/visibility.hpp"

#include <array>
#include <cmath>
#include <map>
#include <memory>

#include "core/error.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/map_observations.hpp"
#include "raster/sem_points.hpp"

namespace umbra::gnss {

VisibilityResult predict_visibility(const raster::RasterSource& dsm,
                                    const std::vector<Observation>& observations,
                                    const kernels::SemSettings& settings,
                                    kernels::Backend& backend) {
  settings.validate();
  // The table on the DSM's grid, every receiver position once; the masks are in the DSM's grid
  // azimuths, so one convergence (the DSM's) turns every satellite azimuth.
  const MapObservations placed = place_observations(
      observations, dsm.georef().crs_wkt, dsm.path().string(), dsm_grid_convergence_deg(dsm));
  // SEMs of the positions (nullopt: off the DSM or on nodata), one DSM read.
  std::vector<raster::WorldPoint> points;
  for (std::size_t p = 0; p < placed.positions(); ++p)
    points.push_back({std::to_string(p), placed.x[p], placed.y[p]});
  const std::vector<std::optional<raster::PointMask>> masks =
      raster::sem_at_points_or_skip(dsm, points, settings, backend);

  VisibilityResult result;
  result.positions = placed.positions();
  std::map<SatId, SatelliteVisibility> per_sat;
  result.rows.reserve(observations.size());
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    const std::size_t p = placed.receiver[i];
    VisibilityRow row{&o, placed.x[p], placed.y[p], NAN, Predicted::outside};
    if (!masks[p]) {
      ++result.outside;
      result.rows.push_back(row);
      continue;
    }
    const int a = settings.nearest_azimuth(placed.grid_az_deg[i]);
    row.mask_deg = masks[p]->elevation_deg[a];
    row.predicted = o.el_deg > row.mask_deg ? Predicted::los : Predicted::blocked;
    result.rows.push_back(row);
    SatelliteVisibility& s = per_sat[o.sat];
    s.sat = o.sat;
    ++s.rows;
    const bool blocked = row.predicted == Predicted::blocked;
    s.below_mask += blocked;
    if (!o.missing()) {
      ++s.received;
      if (blocked) ++s.received_below;
      if (o.has_cn0()) {
        (blocked ? s.cn0_sum_below : s.cn0_sum_above) += o.cn0_dbhz;
        ++(blocked ? s.cn0_below : s.cn0_above);
      }
    }
  }
  for (const auto& [sat, s] : per_sat) result.satellites.push_back(s);
  return result;
}

}  // namespace umbra::gnss

#include "gnss/visibility.hpp"

#include <array>
#include <cmath>
#include <map>
#include <memory>

#include "core/error.hpp"
#include "gnss/dsm_frame.hpp"
#include "raster/sem_points.hpp"

namespace umbra::gnss {

VisibilityResult predict_visibility(const raster::RasterSource& dsm,
                                    const std::vector<Observation>& observations,
                                    const kernels::SemSettings& settings,
                                    kernels::Backend& backend) {
  settings.validate();
  const EcefToDsm to_dsm(dsm);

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
  // SEMs of the positions (nullopt: off the DSM or on nodata), one DSM read.
  std::vector<raster::WorldPoint> points;
  for (std::size_t p = 0; p < xy.size(); ++p)
    points.push_back({std::to_string(p), xy[p][0], xy[p][1]});
  const std::vector<std::optional<raster::PointMask>> masks =
      raster::sem_at_points_or_skip(dsm, points, settings, backend);

  VisibilityResult result;
  result.positions = xy.size();
  const double convergence = dsm_grid_convergence_deg(dsm);  // true -> grid azimuth
  std::map<SatId, SatelliteVisibility> per_sat;
  result.rows.reserve(observations.size());
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const Observation& o = observations[i];
    const std::size_t p = of_observation[i];
    VisibilityRow row{&o, xy[p][0], xy[p][1], NAN, Predicted::outside};
    if (!masks[p]) {
      ++result.outside;
      result.rows.push_back(row);
      continue;
    }
    const int a = settings.nearest_azimuth(o.az_deg - convergence);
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

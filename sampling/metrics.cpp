#include "sampling/metrics.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/angles.hpp"
#include "gnss/dsm_frame.hpp"
#include "sampling/plan_rays.hpp"

namespace umbra::sampling {

void fill_metrics(std::vector<double> d, FootprintMetrics& m) {
  std::sort(d.begin(), d.end());
  for (std::size_t k = 0; k < kIntersectionDistances.size(); ++k)
    m.intersections[k] = static_cast<std::uint64_t>(
        std::upper_bound(d.begin(), d.end(), kIntersectionDistances[k]) - d.begin());
  for (std::size_t k = 0; k < kWindowCounts.size(); ++k)
    m.windows[k] = d.size() >= kWindowCounts[k] ? std::optional<double>(d[kWindowCounts[k] - 1])
                                                : std::nullopt;
}

std::vector<FootprintMetrics> sampling_metrics(std::span<const gnss::Observation> observations,
                                               const raster::FootprintSet& footprints,
                                               const std::string& source) {
  // Receivers in the footprints' CRS: repeated positions converted once.
  const gnss::EcefToDsm frame(footprints.crs_wkt, source);
  struct Placed {
    double x, y, h, sin_az, cos_az, tan_el;
  };
  std::vector<Placed> placed(observations.size());
  gnss::Vec3 last_ecef = gnss::Vec3::Constant(NAN), last_local = gnss::Vec3::Zero();
  double convergence = 0;
  for (std::size_t i = 0; i < observations.size(); ++i) {
    const gnss::Observation& o = observations[i];
    if (o.receiver != last_ecef) {
      last_ecef = o.receiver;
      last_local = frame.from_ecef(o.receiver);
      // Grid azimuth: the footprints' CRS north differs from true north by the convergence.
      convergence = frame.grid_convergence_deg(last_local.x(), last_local.y());
    }
    const double az = deg_to_rad(o.az_deg - convergence);
    placed[i] = {last_local.x(), last_local.y(), last_local.z(),
                 std::sin(az),   std::cos(az),   std::tan(deg_to_rad(o.el_deg))};
  }
  std::vector<FootprintMetrics> out(footprints.footprints.size());
  tbb::parallel_for(std::size_t{0}, out.size(), [&](std::size_t f) {
    const raster::Footprint& fp = footprints.footprints[f];
    const PlanPolygon polygon = make_plan_polygon(fp.rings);
    FootprintMetrics& m = out[f];
    m.id = fp.id, m.height_m = fp.height_m, m.roof_m = fp.roof_m;
    std::vector<double> vertical;
    for (const Placed& p : placed) {
      const RayHit hit = first_entry(polygon, p.x, p.y, p.sin_az, p.cos_az);
      if (hit.kind == RayHitKind::inside) ++m.receivers_inside;
      if (hit.kind != RayHitKind::enters) continue;
      vertical.push_back(std::abs(p.h + hit.distance_m * p.tan_el - fp.roof_m));
    }
    fill_metrics(std::move(vertical), m);
  });
  return out;
}

}  // namespace umbra::sampling

#include "sampling/metrics.hpp"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <ostream>

#include "core/angles.hpp"
#include "gnss/map_observations.hpp"
#include "raster/footprint_geometry.hpp"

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
  // Receivers in the footprints' CRS, azimuths from its grid north (convergence at each
  // receiver).
  const gnss::MapObservations map =
      gnss::place_observations(observations, footprints.crs_wkt, source);
  struct Placed {
    double x, y, h, sin_az, cos_az, tan_el;
  };
  std::vector<Placed> placed(map.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    const double az = deg_to_rad(map.grid_az_deg[i]);
    placed[i] = {map.receiver_x(i), map.receiver_y(i), map.receiver_z(i),
                 std::sin(az),      std::cos(az),      map.tan_el[i]};
  }
  std::vector<FootprintMetrics> out(footprints.footprints.size());
  tbb::parallel_for(std::size_t{0}, out.size(), [&](std::size_t f) {
    const raster::Footprint& fp = footprints.footprints[f];
    const raster::PlanPolygon polygon = raster::make_plan_polygon(fp.rings);
    FootprintMetrics& m = out[f];
    m.id = fp.id, m.height_m = fp.height_m, m.roof_m = fp.roof_m;
    std::vector<double> vertical;
    for (const Placed& p : placed) {
      const raster::RayHit hit = raster::first_entry(polygon, p.x, p.y, p.sin_az, p.cos_az);
      if (hit.kind == raster::RayHitKind::inside) ++m.receivers_inside;
      if (hit.kind != raster::RayHitKind::enters) continue;
      vertical.push_back(std::abs(p.h + hit.distance_m * p.tan_el - fp.roof_m));
    }
    fill_metrics(std::move(vertical), m);
  });
  return out;
}

std::string metric_name(double d) { return std::isinf(d) ? "I_inf" : fmt::format("I_{:g}", d); }

void write_metrics_csv(std::ostream& out, const std::vector<FootprintMetrics>& ms) {
  out << "footprint,height_m,roof_m,receivers_inside";
  for (double d : kIntersectionDistances) out << "," << metric_name(d);
  for (auto n : kWindowCounts) out << ",W_" << n;
  out << "\n";
  for (const auto& m : ms) {
    out << fmt::format("{},{:.3f},{:.3f},{}", m.id, m.height_m, m.roof_m, m.receivers_inside);
    for (auto i : m.intersections) out << "," << i;
    for (const auto& w : m.windows) out << "," << (w ? fmt::format("{:.3f}", *w) : "");
    out << "\n";
  }
}

}  // namespace umbra::sampling

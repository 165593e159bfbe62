#include "mapping/footprint_signals.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/default_init_allocator.hpp"
#include "core/error.hpp"
#include "kernels/footprint_ray_kernel.hpp"
#include "raster/footprint_geometry.hpp"

namespace umbra::mapping {

void SignalSettings::validate() const {
  if (!std::isnan(impute_dbhz) && !(impute_dbhz >= 0 && impute_dbhz <= 80))
    fail("--impute {} dB-Hz is not a C/N0 (0..80, or 'none')", impute_dbhz);
  if (!(min_elevation_deg >= 0 && min_elevation_deg < 90))
    fail("--min-elevation {} must be in [0, 90) degrees", min_elevation_deg);
  if (!(max_rise_m > 0 && max_rise_m <= 2000))
    fail("--max-rise {} must be in (0, 2000] m", max_rise_m);
  if (!std::isfinite(height_offset_m) || std::abs(height_offset_m) > 200)
    fail("--height-offset {} m is not a geoid undulation (|N| <= 200)", height_offset_m);
}

FootprintSignals cross_footprints(const gnss::MapObservations& obs,
                                  const raster::BuildingSet& buildings,
                                  const SignalSettings& settings, kernels::Backend& backend) {
  settings.validate();
  FootprintSignals out;
  // The footprints as edges in a local frame (floats hold centimetres within 100 km of it).
  std::vector<raster::PlanPolygon> polygons;
  for (const raster::Building& b : buildings.buildings)
    polygons.push_back(raster::make_plan_polygon(b.rings));
  const raster::PlanBox extent = raster::extent_of(polygons);
  const double ox = std::round(0.5 * (extent.xmin + extent.xmax));
  const double oy = std::round(0.5 * (extent.ymin + extent.ymax));
  std::vector<float> boxes, edges;
  std::vector<std::uint32_t> edge_first{0};
  for (const raster::PlanPolygon& p : polygons) {
    boxes.insert(boxes.end(), {static_cast<float>(p.xmin - ox), static_cast<float>(p.ymin - oy),
                               static_cast<float>(p.xmax - ox), static_cast<float>(p.ymax - oy)});
    double along = 0;
    for (const raster::Ring& r : p.rings)
      for (std::size_t i = 0; i + 1 < r.size(); ++i) {
        const double length = std::hypot(r[i + 1][0] - r[i][0], r[i + 1][1] - r[i][1]);
        edges.insert(edges.end(),
                     {static_cast<float>(r[i][0] - ox), static_cast<float>(r[i][1] - oy),
                      static_cast<float>(r[i + 1][0] - ox), static_cast<float>(r[i + 1][1] - oy),
                      static_cast<float>(along), static_cast<float>(length)});
        along += length;
      }
    out.perimeter_length_m.push_back(along);
    edge_first.push_back(static_cast<std::uint32_t>(edges.size() / kFootprintEdgeFloats));
  }
  // One path per usable observation.
  std::vector<float> paths;
  std::vector<std::uint32_t> rows;
  std::vector<float> cn0;
  paths.reserve(obs.size() * kFootprintPathFloats);
  rows.reserve(obs.size());
  cn0.reserve(obs.size());
  for (std::size_t i = 0; i < obs.size(); ++i) {
    float c;
    if (!obs.received[i]) {
      if (std::isnan(settings.impute_dbhz)) {
        ++out.unusable;
        continue;
      }
      c = static_cast<float>(settings.impute_dbhz);
      ++out.missing_imputed;
    } else if (std::isfinite(obs.cn0_dbhz[i])) {
      c = static_cast<float>(obs.cn0_dbhz[i]);
    } else {
      ++out.unusable;
      continue;
    }
    if (!(obs.el_deg[i] > settings.min_elevation_deg) || !(obs.tan_el[i] > 0)) {
      ++out.unusable;
      continue;
    }
    const double az = obs.grid_az_deg[i] * std::numbers::pi / 180.0;
    const double reach = std::min(settings.max_rise_m / obs.tan_el[i], 20000.0);
    paths.insert(paths.end(),
                 {static_cast<float>(obs.receiver_x(i) - ox),
                  static_cast<float>(obs.receiver_y(i) - oy), static_cast<float>(std::sin(az)),
                  static_cast<float>(std::cos(az)), static_cast<float>(reach)});
    rows.push_back(static_cast<std::uint32_t>(i));
    cn0.push_back(c);
  }
  const std::size_t n = rows.size();
  constexpr std::size_t K = kFootprintRayCapacity;
  // The kernel writes a path's first min(count, K) entries and nothing reads the others: the
  // arrays are left unwritten (their pages first touched by the kernel's threads).
  std::vector<std::uint32_t> count(n);
  std::vector<std::uint32_t, DefaultInitAllocator<std::uint32_t>> footprint(n * K);
  std::vector<float, DefaultInitAllocator<float>> distance(n * K), perimeter(n * K);
  const kernels::FootprintEdges fe{boxes, edge_first, edges};
  backend.get<kernels::FootprintRayKernel>().cross(fe, paths,
                                                   {count, footprint, distance, perimeter});
  out.first.push_back(0);
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint32_t kept = std::min<std::uint32_t>(count[r], K);
    if (count[r] > K) ++out.paths_beyond_capacity;
    bool inside = false;
    for (std::uint32_t k = 0; k < kept; ++k) inside = inside || perimeter[r * K + k] < 0;
    const std::size_t i = rows[r];
    if (inside) {
      ++out.paths_inside;
      out.inside_rows.push_back(static_cast<std::uint32_t>(i));
      continue;
    }
    if (kept == 0) continue;
    const double z = obs.receiver_z(i) - settings.height_offset_m;
    for (std::uint32_t k = 0; k < kept; ++k)
      out.crossings.push_back({footprint[r * K + k],
                               static_cast<float>(z + distance[r * K + k] * obs.tan_el[i]),
                               perimeter[r * K + k]});
    out.first.push_back(static_cast<std::uint32_t>(out.crossings.size()));
    out.cn0_dbhz.push_back(cn0[r]);
    out.observation.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

}  // namespace umbra::mapping

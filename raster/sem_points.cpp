#include "raster/sem_points.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "raster/tile_window.hpp"

namespace umbra::raster {

namespace {

// The masks of `points`; off-grid and nodata points are refused (throw) or left empty.
std::vector<std::optional<PointMask>> masks_at(const RasterSource& dsm,
                                               std::span<const WorldPoint> points,
                                               const kernels::SemSettings& settings,
                                               kernels::Backend& backend, bool skip_invalid) {
  settings.validate();
  const Georef& g = dsm.georef();
  std::vector<std::optional<PointMask>> masks(points.size());
  std::int64_t r0 = g.height, r1 = -1, c0 = g.width, c1 = -1;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const WorldPoint& p = points[i];
    const CellIndex cell = g.transform.cell_at(p.x, p.y);
    if (cell.row < 0 || cell.col < 0 || cell.row >= g.height || cell.col >= g.width) {
      if (skip_invalid) continue;
      fail("{}: point {} ({}, {}) lies outside the DSM (x {} .. {}, y {} .. {})",
           dsm.path().string(), p.id, p.x, p.y, g.transform.origin_x,
           g.transform.origin_x + g.width * g.transform.cell_width_m,
           g.transform.origin_y - g.height * g.transform.cell_height_m, g.transform.origin_y);
    }
    masks[i] = PointMask{p, cell, 0.0, {}, {}, {}, {}};
    r0 = std::min(r0, cell.row);
    r1 = std::max(r1, cell.row);
    c0 = std::min(c0, cell.col);
    c1 = std::max(c1, cell.col);
  }
  if (r1 < 0) return masks;  // no point on the grid
  const std::int64_t halo =
      halo_cells(g.transform, settings.max_distance_m, std::max(g.width, g.height));
  const std::int64_t wr0 = std::max<std::int64_t>(0, r0 - halo);
  const std::int64_t wc0 = std::max<std::int64_t>(0, c0 - halo);
  const std::int64_t wr1 = std::min(g.height - 1, r1 + halo);
  const std::int64_t wc1 = std::min(g.width - 1, c1 + halo);
  const Raster<float> window = dsm.read_window(wr0, wc0, wc1 - wc0 + 1, wr1 - wr0 + 1);

  std::vector<CellIndex> targets;
  std::vector<std::size_t> of_target;
  for (std::size_t i = 0; i < masks.size(); ++i) {
    if (!masks[i]) continue;
    PointMask& m = *masks[i];
    const CellIndex local{m.cell.row - wr0, m.cell.col - wc0};
    m.ground_m = window.at(local.row, local.col);
    if (std::isnan(m.ground_m)) {
      if (skip_invalid) {
        masks[i].reset();
        continue;
      }
      fail("{}: point {} ({}, {}) falls on a nodata cell (row {}, col {})", dsm.path().string(),
           m.point.id, m.point.x, m.point.y, m.cell.row, m.cell.col);
    }
    targets.push_back(local);
    of_target.push_back(i);
  }

  const int azimuths = settings.azimuth_count();
  const std::size_t n = targets.size() * static_cast<std::size_t>(azimuths);
  std::vector<float> elevation(n);
  std::vector<std::uint8_t> edge(n);
  std::vector<std::uint32_t> nodata(n);
  std::vector<float> distance(n);
  const kernels::HeightGrid grid{window.view(), g.transform.cell_width_m,
                                 g.transform.cell_height_m};
  if (!targets.empty())
    backend.get<kernels::SemKernel>().run(grid, targets, settings,
                                          {elevation, edge, nodata, distance});
  for (std::size_t t = 0; t < targets.size(); ++t) {
    PointMask& m = *masks[of_target[t]];
    const auto first = static_cast<std::ptrdiff_t>(t * azimuths);
    const auto last = first + azimuths;
    m.elevation_deg.assign(elevation.begin() + first, elevation.begin() + last);
    m.edge_reached.assign(edge.begin() + first, edge.begin() + last);
    m.nodata_cells.assign(nodata.begin() + first, nodata.begin() + last);
    m.horizon_distance_m.assign(distance.begin() + first, distance.begin() + last);
  }
  return masks;
}

}  // namespace

std::vector<PointMask> sem_at_points(const RasterSource& dsm, std::span<const WorldPoint> points,
                                     const kernels::SemSettings& settings,
                                     kernels::Backend& backend) {
  std::vector<PointMask> out;
  for (auto& m : masks_at(dsm, points, settings, backend, false)) out.push_back(std::move(*m));
  return out;
}

std::vector<std::optional<PointMask>> sem_at_points_or_skip(const RasterSource& dsm,
                                                            std::span<const WorldPoint> points,
                                                            const kernels::SemSettings& settings,
                                                            kernels::Backend& backend) {
  return masks_at(dsm, points, settings, backend, true);
}

void write_masks_csv(std::ostream& out, std::span<const PointMask> masks,
                     const kernels::SemSettings& settings) {
  out << "point,x,y,azimuth_deg,elevation_deg,edge_reached\n";
  for (const PointMask& m : masks)
    for (std::size_t a = 0; a < m.elevation_deg.size(); ++a)
      out << fmt::format("{},{:.3f},{:.3f},{:g},{:.4f},{}\n", m.point.id, m.point.x, m.point.y,
                         settings.azimuth_deg(static_cast<int>(a)), m.elevation_deg[a],
                         m.edge_reached[a] != 0 ? 1 : 0);
}

void write_masks_json(std::ostream& out, std::span<const PointMask> masks,
                      const kernels::SemSettings& settings, const std::string& dsm_name) {
  nlohmann::json doc;
  doc["dsm"] = dsm_name;
  doc["azimuth_step_deg"] = settings.azimuth_step_deg;
  doc["max_distance_m"] = std::isfinite(settings.max_distance_m)
                              ? nlohmann::json(settings.max_distance_m)
                              : nlohmann::json(nullptr);
  doc["observer_height_m"] = settings.observer_height_m;
  doc["method"] = std::string(kernels::to_string(settings.method));
  nlohmann::json list = nlohmann::json::array();
  for (const PointMask& m : masks) {
    nlohmann::json p;
    p["point"] = m.point.id;
    p["x"] = m.point.x;
    p["y"] = m.point.y;
    p["row"] = m.cell.row;
    p["col"] = m.cell.col;
    p["ground_m"] = m.ground_m;
    std::vector<double> azimuth, elevation;
    std::vector<bool> edge;
    for (std::size_t a = 0; a < m.elevation_deg.size(); ++a) {
      azimuth.push_back(settings.azimuth_deg(static_cast<int>(a)));
      elevation.push_back(std::round(m.elevation_deg[a] * 1e4) / 1e4);
      edge.push_back(m.edge_reached[a] != 0);
    }
    p["azimuth_deg"] = azimuth;
    p["elevation_deg"] = elevation;
    p["edge_reached"] = edge;
    p["nodata_cells"] = m.nodata_cells;
    std::vector<nlohmann::json> distance;
    for (float d : m.horizon_distance_m)
      distance.push_back(std::isnan(d) ? nlohmann::json(nullptr)
                                       : nlohmann::json(std::round(d * 1e3) / 1e3));
    p["horizon_distance_m"] = distance;
    list.push_back(std::move(p));
  }
  doc["points"] = std::move(list);
  out << doc.dump(1) << "\n";
}

}  // namespace umbra::raster

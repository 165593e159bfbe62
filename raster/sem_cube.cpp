#include "raster/sem_cube.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "kernels/sem_rays.hpp"
#include "raster/sem_bulk.hpp"
#include "raster/sem_products.hpp"

namespace umbra::raster {

std::optional<SemCubeInfo> read_cube_info(const RasterSource& cube) {
  const auto meta = cube.metadata();
  const auto step = meta.find(kMetaAzimuthStep);
  const auto encoding = meta.find(kMetaEncoding);
  if (step == meta.end() || encoding == meta.end()) return std::nullopt;
  SemCubeInfo info;
  try {
    info.settings.azimuth_step_deg = std::stod(step->second);
    if (auto it = meta.find(kMetaMaxDistance); it != meta.end() && it->second != "inf")
      info.settings.max_distance_m = std::stod(it->second);
    if (auto it = meta.find(kMetaObserverHeight); it != meta.end())
      info.settings.observer_height_m = std::stod(it->second);
    if (auto it = meta.find(kMetaMethod); it != meta.end())
      info.settings.method = kernels::parse_sem_method(it->second);
  } catch (const std::exception&) {
    fail("{}: damaged umbra SEM metadata", cube.path().string());
  }
  info.is_float = encoding->second.rfind("float32", 0) == 0;
  info.settings.validate();
  if (info.settings.azimuth_count() != cube.band_count())
    fail("{}: metadata says {} azimuths, the file has {} bands", cube.path().string(),
         info.settings.azimuth_count(), cube.band_count());
  return info;
}

namespace {
float decode(float raw, bool is_float) {
  if (is_float)
    return raw == kFloatNodata || std::isnan(raw) ? std::numeric_limits<float>::quiet_NaN() : raw;
  return raw == kCubeNodata ? std::numeric_limits<float>::quiet_NaN()
                            : static_cast<float>(dequantise_mask(static_cast<std::uint8_t>(raw)));
}
}  // namespace

Raster<float> cube_band_deg(const RasterSource& cube, const SemCubeInfo& info, double azimuth_deg) {
  const double index = azimuth_deg / info.settings.azimuth_step_deg;
  const long band = std::lround(index);
  if (std::fabs(index - static_cast<double>(band)) > 1e-9 || band < 0 ||
      band >= info.settings.azimuth_count())
    fail("{}: azimuth {} deg is not in the cube (0 .. {} deg in steps of {} deg)",
         cube.path().string(), azimuth_deg, 360.0 - info.settings.azimuth_step_deg,
         info.settings.azimuth_step_deg);
  // Read raw (no nodata substitution by RasterSource: we decode ourselves).
  Raster<float> raw =
      cube.read_window(0, 0, cube.georef().width, cube.georef().height, static_cast<int>(band) + 1);
  for (float& v : raw.data)
    if (!std::isnan(v)) v = decode(v, info.is_float);
  raw.nodata = std::numeric_limits<float>::quiet_NaN();
  return raw;
}

std::vector<PointMask> cube_masks_at(const RasterSource& cube, const SemCubeInfo& info,
                                     std::span<const WorldPoint> points) {
  const Georef& g = cube.georef();
  const int azimuths = info.settings.azimuth_count();
  const kernels::HeightGrid geometry{
      {nullptr, g.width, g.height, g.width}, g.transform.cell_width_m, g.transform.cell_height_m};
  const kernels::RayTable rays(info.settings, geometry);
  std::vector<PointMask> masks;
  for (const WorldPoint& p : points) {
    const CellIndex cell = g.transform.cell_at(p.x, p.y);
    if (!geometry.heights.contains(cell.row, cell.col))
      fail("{}: point {} ({}, {}) lies outside the cube", cube.path().string(), p.id, p.x, p.y);
    const std::vector<float> raw = cube.read_window_all_bands(cell.row, cell.col, 1, 1);
    PointMask m{p, cell, std::numeric_limits<double>::quiet_NaN(), {}, {}, {}, {}};
    for (int a = 0; a < azimuths; ++a) {
      m.elevation_deg.push_back(decode(raw[a], info.is_float));
      m.edge_reached.push_back(rays.first_outside(a, cell) <= rays.length(a) ? 1 : 0);
    }
    if (std::isnan(m.elevation_deg.front()))
      fail("{}: point {} ({}, {}) is a nodata cell of the cube (not a target of the bulk run)",
           cube.path().string(), p.id, p.x, p.y);
    masks.push_back(std::move(m));
  }
  return masks;
}

}  // namespace umbra::raster

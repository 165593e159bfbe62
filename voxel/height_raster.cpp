#include "voxel/height_raster.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "raster/gdal_io.hpp"
#include "raster/png_render.hpp"

namespace umbra::voxel {
namespace {

// The band: heights whose evidence is within a factor e of the best one's.
constexpr double kBand = 1.0;

}  // namespace

HeightRaster height_raster(const VoxelMap& map, const ColumnEvidence& e, float prior_log_odds) {
  HeightRaster h;
  const double res = map.volume.resolution;
  const OctomapGrid grid = map.grid();
  h.georef.width = e.width;
  h.georef.height = e.height;
  h.georef.crs_wkt = map.volume.crs_wkt;
  const double west = map.volume.origin[0] + grid.centre(e.first.x) - 0.5 * res;
  const double south = map.volume.origin[1] + grid.centre(e.first.y) - 0.5 * res;
  h.georef.transform = {west, res, south + e.height * res, res};
  const auto n = static_cast<std::size_t>(e.width) * static_cast<std::size_t>(e.height);
  // The evidence of every known voxel of the box, column by column, bottom up.
  struct Cell {
    std::uint32_t column;
    AxisKey z;
    float evidence;
  };
  std::vector<Cell> cells;
  cells.reserve(map.bricks.known_voxels());
  const AxisKey floor_key = map.min_key().z, top_key = map.max_key().z;
  map.bricks.for_each([&](const VoxelKey& k, float v) {
    const std::int64_t cx = k.x - e.first.x, cy = k.y - e.first.y;
    if (cx < 0 || cy < 0 || cx >= e.width || cy >= e.height || k.z < floor_key || k.z > top_key)
      return;
    // Row 0 is north: the column with the largest y key.
    cells.push_back(
        {static_cast<std::uint32_t>((e.height - 1 - cy) * e.width + cx), k.z, v - prior_log_odds});
  });
  std::sort(cells.begin(), cells.end(), [](const Cell& a, const Cell& b) {
    return a.column != b.column ? a.column < b.column : a.z < b.z;
  });
  const float floor_z = static_cast<float>(map.volume.bounds.min[2]);
  const auto top_of = [&](AxisKey k) {
    return static_cast<float>(map.volume.origin[2] + grid.centre(k) + 0.5 * res);
  };
  h.height.assign(n, std::numeric_limits<float>::quiet_NaN());
  h.low = h.height;
  h.high = h.height;
  h.rays.resize(n);
  h.los.resize(n);
  h.blocked.resize(n);
  for (int row = 0; row < e.height; ++row)
    for (int col = 0; col < e.width; ++col) {
      const auto i = static_cast<std::size_t>(row * e.width + col);
      const auto src = static_cast<std::size_t>((e.height - 1 - row) * e.width + col);
      h.rays[i] = e.rays[src];
      h.los[i] = e.los[src];
      h.blocked[i] = e.blocked[src];
    }
  // Per column, the LOD1 height: the h that maximises the summed evidence of the voxels below
  // it (solid below h, free above); the band holds every h within kBand of that maximum.
  for (std::size_t a = 0; a < cells.size();) {
    std::size_t b = a;
    while (b < cells.size() && cells[b].column == cells[a].column) ++b;
    const std::uint32_t column = cells[a].column;
    if (h.rays[column] > 0) {
      double sum = 0.0, best = 0.0;
      float best_z = floor_z;
      for (std::size_t c = a; c < b; ++c) {
        sum += cells[c].evidence;
        if (sum > best) {
          best = sum;
          best_z = top_of(cells[c].z);
        }
      }
      float low = best_z, high = best_z;
      if (best_z == floor_z || 0.0 >= best - kBand) low = floor_z;
      sum = 0.0;
      for (std::size_t c = a; c < b; ++c) {
        sum += cells[c].evidence;
        if (sum >= best - kBand) {
          low = std::min(low, top_of(cells[c].z));
          high = std::max(high, top_of(cells[c].z));
        }
      }
      h.height[column] = best_z;
      h.low[column] = low;
      h.high[column] = high;
    }
    a = b;
  }
  // Columns some ray crossed with no known voxel: the floor.
  for (std::size_t i = 0; i < n; ++i)
    if (h.rays[i] > 0 && std::isnan(h.height[i])) h.height[i] = h.low[i] = h.high[i] = floor_z;
  return h;
}

void write_height_raster(const HeightRaster& h, const std::filesystem::path& path) {
  constexpr int kBands = 6;
  raster::GeoTiffWriter writer(path, h.georef, kBands, raster::PixelType::float32,
                               std::numeric_limits<double>::quiet_NaN(),
                               raster::Compression::deflate);
  static const char* const kNames[kBands] = {"height_m", "height_low_m", "height_high_m",
                                             "rays",     "los",          "blocked"};
  for (int b = 0; b < kBands; ++b) writer.set_band_description(b + 1, kNames[b]);
  // Strips of whole blocks: the writer encodes what each call gave, so that a row at a time
  // would compress every block again for each of its rows (128 times the work).
  constexpr std::int64_t kStrip = 128;
  const std::int64_t w = h.georef.width;
  std::vector<float> strip(static_cast<std::size_t>(w * kStrip) * kBands);
  for (std::int64_t first = 0; first < h.georef.height; first += kStrip) {
    const std::int64_t rows = std::min(kStrip, h.georef.height - first);
    for (std::int64_t k = 0; k < rows * w; ++k) {
      const auto i = static_cast<std::size_t>(first * w + k);
      float* px = &strip[static_cast<std::size_t>(k) * kBands];
      px[0] = h.height[i];
      px[1] = h.low[i];
      px[2] = h.high[i];
      px[3] = static_cast<float>(h.rays[i]);
      px[4] = static_cast<float>(h.los[i]);
      px[5] = static_cast<float>(h.blocked[i]);
    }
    writer.write_window(first, 0, w, rows, strip.data());
  }
  writer.commit();
}

void write_height_png(const HeightRaster& h, double low, double high,
                      const std::filesystem::path& path) {
  raster::Raster<float> r;
  r.georef = h.georef;
  r.nodata = std::numeric_limits<double>::quiet_NaN();
  r.data = h.height;
  raster::ColourScale scale;
  scale.min = low;
  scale.max = high;
  scale.label = "voxel map height (m)";
  raster::write_colour_png(path, r, scale);
}

void write_slice_png(const VoxelMap& map, double northing, const std::filesystem::path& path) {
  const OctomapGrid grid = map.grid();
  const VoxelKey lo = map.min_key(), hi = map.max_key();
  const double local_y = northing - map.volume.origin[1];
  const AxisKey ky = grid.key(static_cast<float>(local_y));
  if (ky < lo.y || ky > hi.y)
    fail("--slice-png: northing {:.3f} is outside the map's box", northing);
  raster::Raster<float> r;
  const double res = map.volume.resolution;
  r.georef.width = hi.x - lo.x + 1;
  r.georef.height = hi.z - lo.z + 1;
  // x along the slice, z up: a "raster" whose rows are heights (no CRS: it is a section).
  r.georef.transform = {map.volume.origin[0] + grid.centre(lo.x) - 0.5 * res, res,
                        map.volume.origin[2] + grid.centre(hi.z) + 0.5 * res, res};
  r.nodata = std::numeric_limits<double>::quiet_NaN();
  r.data.assign(static_cast<std::size_t>(r.georef.width * r.georef.height),
                std::numeric_limits<float>::quiet_NaN());
  for (AxisKey z = lo.z; z <= hi.z; ++z)
    for (AxisKey x = lo.x; x <= hi.x; ++x)
      if (const float* v = map.bricks.find({x, ky, z}))
        r.data[static_cast<std::size_t>((hi.z - z) * r.georef.width + (x - lo.x))] =
            static_cast<float>(1.0 / (1.0 + std::exp(-static_cast<double>(*v))));
  raster::ColourScale scale;
  scale.colormap = "magma";
  scale.min = 0.0;
  scale.max = 1.0;
  scale.label = "P(occupied)";
  raster::write_colour_png(path, r, scale);
}

}  // namespace umbra::voxel

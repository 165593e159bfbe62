#include "voxel/entropy_raster.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/error.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::voxel {

double voxel_entropy_bits(float log_odds) {
  const double p = 1.0 / (1.0 + std::exp(-static_cast<double>(log_odds)));
  const auto term = [](double q) { return q > 0.0 ? -q * std::log2(q) : 0.0; };
  return term(p) + term(1.0 - p);
}

void check_entropy_raster(const VoxelMap& map, const std::filesystem::path& path) {
  const VoxelKey lo = map.min_key(), hi = map.max_key();
  const std::int64_t width = hi.x - lo.x + 1, height = hi.y - lo.y + 1, layers = hi.z - lo.z + 1;
  const double voxels =
      static_cast<double>(width) * static_cast<double>(height) * static_cast<double>(layers);
  if (voxels > 5e8)
    fail(
        "--entropy {}: the box has {:.3g} voxels ({} x {} x {}); at most 5e8 fit a raster "
        "here: use a coarser --resolution or a smaller box",
        path.string(), voxels, width, height, layers);
  if (layers > 65535)
    fail("--entropy {}: {} voxel layers is more than a GeoTIFF's 65535 bands", path.string(),
         layers);
}

void write_entropy_raster(const VoxelMap& map, const std::filesystem::path& path) {
  check_entropy_raster(map, path);
  const VoxelKey lo = map.min_key(), hi = map.max_key();
  const std::int64_t width = hi.x - lo.x + 1, height = hi.y - lo.y + 1, layers = hi.z - lo.z + 1;
  const double voxels =
      static_cast<double>(width) * static_cast<double>(height) * static_cast<double>(layers);
  const double res = map.volume.resolution;
  const OctomapGrid grid = map.grid();
  raster::Georef g;
  g.width = width;
  g.height = height;
  g.crs_wkt = map.volume.crs_wkt;
  const double west = map.volume.origin[0] + grid.centre(lo.x) - 0.5 * res;
  const double north = map.volume.origin[1] + grid.centre(hi.y) + 0.5 * res;
  g.transform = {west, res, north, res};
  // Pixel-interleaved: the layers of a column side by side, rows from the north.
  std::vector<float> cube(static_cast<std::size_t>(voxels),
                          std::numeric_limits<float>::quiet_NaN());
  map.bricks.for_each([&](const VoxelKey& k, float v) {
    if (k.x < lo.x || k.x > hi.x || k.y < lo.y || k.y > hi.y || k.z < lo.z || k.z > hi.z) return;
    const auto row = static_cast<std::size_t>(hi.y - k.y),
               col = static_cast<std::size_t>(k.x - lo.x);
    cube[(row * static_cast<std::size_t>(width) + col) * static_cast<std::size_t>(layers) +
         static_cast<std::size_t>(k.z - lo.z)] = static_cast<float>(voxel_entropy_bits(v));
  });
  raster::GeoTiffWriter writer(path, g, static_cast<int>(layers), raster::PixelType::float32,
                               std::numeric_limits<double>::quiet_NaN(),
                               raster::Compression::deflate);
  for (std::int64_t z = 0; z < layers; ++z) {
    const double bottom =
        map.volume.origin[2] + grid.centre(lo.z + static_cast<AxisKey>(z)) - 0.5 * res;
    writer.set_band_description(static_cast<int>(z + 1),
                                fmt::format("entropy_bits_z{:.2f}_{:.2f}m", bottom, bottom + res));
  }
  writer.set_metadata("UMBRA_QUANTITY", "posterior entropy of P(occupied), bits");
  const auto row_values = static_cast<std::size_t>(width * layers);
  // Strips of whole 128-row blocks (a row at a time would encode each block 128 times).
  for (std::int64_t r = 0; r < height; r += 128)
    writer.write_window(r, 0, width, std::min<std::int64_t>(128, height - r),
                        cube.data() + static_cast<std::size_t>(r) * row_values);
  writer.commit();
}

}  // namespace umbra::voxel

#include "raster/synthetic_city.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "core/error.hpp"

namespace umbra::raster {
namespace {

// Uniform integer in [lo, hi] from raw generator output (distributions are not portable).
std::int64_t uniform(std::mt19937_64& rng, std::int64_t lo, std::int64_t hi) {
  return lo + static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(hi - lo + 1));
}

}  // namespace

Raster<float> synthetic_city(const SyntheticCity& spec) {
  if (spec.width < 1 || spec.height < 1 || spec.width * spec.height > (1ll << 34))
    fail("synthetic DSM of {}x{} cells: size out of range", spec.width, spec.height);
  if (!(spec.cell_m > 0.0) || !(spec.nodata_share >= 0.0 && spec.nodata_share <= 1.0))
    fail("synthetic DSM: cell size must be > 0 and the nodata share in [0, 1]");
  Georef g{spec.width, spec.height, {500000.0, spec.cell_m, 6400000.0, spec.cell_m}, ""};
  Raster<float> dsm(g, std::nullopt, 0.0f);
  // Ground: 20 m, rising 1 m per 100 m to the east and undulating 2 m over ~800 m.
  const auto ground = [&](std::int64_t r, std::int64_t c) {
    const double x = static_cast<double>(c) * spec.cell_m, y = static_cast<double>(r) * spec.cell_m;
    return static_cast<float>(20.0 + 0.01 * x + 2.0 * std::sin(x / 130.0) * std::cos(y / 170.0));
  };
  for (std::int64_t r = 0; r < spec.height; ++r)
    for (std::int64_t c = 0; c < spec.width; ++c) dsm.at(r, c) = ground(r, c);
  std::mt19937_64 rng(spec.seed);
  const auto cells = [&](double metres) {
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(metres / spec.cell_m));
  };
  const std::uint64_t nodata_per_million = static_cast<std::uint64_t>(spec.nodata_share * 1e6);
  // Blocks 40-90 m on a side between 12-20 m streets; 1-6 buildings per block.
  for (std::int64_t r0 = 0; r0 < spec.height;) {
    const std::int64_t block_h = cells(static_cast<double>(uniform(rng, 40, 90)));
    for (std::int64_t c0 = 0; c0 < spec.width;) {
      const std::int64_t block_w = cells(static_cast<double>(uniform(rng, 40, 90)));
      const std::int64_t buildings = uniform(rng, 1, 6);
      for (std::int64_t b = 0; b < buildings; ++b) {
        const std::int64_t bw = std::max<std::int64_t>(1, block_w * uniform(rng, 20, 70) / 100);
        const std::int64_t bh = std::max<std::int64_t>(1, block_h * uniform(rng, 20, 70) / 100);
        const std::int64_t br = r0 + uniform(rng, 0, std::max<std::int64_t>(0, block_h - bh));
        const std::int64_t bc = c0 + uniform(rng, 0, std::max<std::int64_t>(0, block_w - bw));
        // Heights 6-60 m, most of them low: the square of a uniform variate.
        const double u = static_cast<double>(uniform(rng, 0, 1000)) / 1000.0;
        const float roof = ground(br, bc) + static_cast<float>(6.0 + 54.0 * u * u);
        const bool gap = (rng() % 1000000) < nodata_per_million;
        for (std::int64_t r = br; r < std::min(br + bh, spec.height); ++r)
          for (std::int64_t c = bc; c < std::min(bc + bw, spec.width); ++c)
            dsm.at(r, c) = gap ? std::numeric_limits<float>::quiet_NaN()
                               : std::max(dsm.at(r, c), roof);  // NaN stays NaN
      }
      c0 += block_w + cells(static_cast<double>(uniform(rng, 12, 20)));
    }
    r0 += block_h + cells(static_cast<double>(uniform(rng, 12, 20)));
  }
  if (nodata_per_million > 0) dsm.nodata = std::numeric_limits<float>::quiet_NaN();
  return dsm;
}

}  // namespace umbra::raster

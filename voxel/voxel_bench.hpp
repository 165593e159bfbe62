#pragma once
// The voxel ray family in `umbra bench`: a synthetic GNSS ray set (receivers 1.5 m above the
// ground of a 200 x 200 x 100 m box at 1 m, satellites at random azimuths and elevations above
// 10 degrees, 30 % of the signals blocked) accumulated with one noisy-OR pass; work = voxel
// updates; the checksum covers the map's log-odds.
#include <memory>

#include "raster/kernel_bench.hpp"

namespace umbra::voxel {

std::unique_ptr<raster::FamilyBench> make_voxel_bench(const raster::BenchBudget& budget);

}  // namespace umbra::voxel

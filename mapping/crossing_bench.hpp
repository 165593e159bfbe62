#pragma once
// `umbra bench --kernel footprint_rays`: the footprint crossing kernel on a synthetic block of
// 160 rectangular footprints (a 16 x 10 grid of 20 x 30 m buildings, 12 m streets, the size of
// the Delft sample) and receivers at random street points with random azimuths and elevations
// above 5 degrees; work = paths x footprints tested; the checksum covers the kept crossings.
#include <memory>

#include "raster/kernel_bench.hpp"

namespace umbra::mapping {

std::unique_ptr<raster::FamilyBench> make_crossing_bench(const raster::BenchBudget& budget);

}  // namespace umbra::mapping

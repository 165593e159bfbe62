#pragma once
// A synthetic urban DSM: a gently sloping ground cut into blocks by streets, each block filled
// with box buildings of random footprint and height, a few with nodata holes. Deterministic for
// a seed on every platform (integer arithmetic on std::mt19937_64 output only). Used by
// `umbra bench` when no DSM is given and by the backend parity tests.
#include <cstdint>

#include "raster/raster.hpp"

namespace umbra::raster {

struct SyntheticCity {
  std::int64_t width = 1000;  // cells
  std::int64_t height = 1000;
  double cell_m = 1.0;
  std::uint64_t seed = 1;
  double nodata_share = 0.0;  // share of buildings whose roof is nodata (a lidar gap)
};

Raster<float> synthetic_city(const SyntheticCity& spec);

}  // namespace umbra::raster

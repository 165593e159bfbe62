#pragma once
// Predicted visibility (seed 003, Section 3): the SEM at each receiver position, and each
// observation classified as line-of-sight (above the mask) or blocked, with the per-satellite
// table of seed 003's Table 1 (observation rate, share of epochs below the mask, C/N0 above and
// below it).
#include <vector>

#include "gnss/observations.hpp"
#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::gnss {

enum class Predicted {
  los,
  blocked,
  outside
};  // outside: the receiver is off the DSM or on nodata

struct VisibilityRow {
  const Observation* obs = nullptr;
  double x = 0, y = 0;  // receiver in the DSM's CRS
  double mask_deg = 0;  // SEM at the observation's azimuth (nearest azimuth of the step)
  Predicted predicted = Predicted::outside;
};

struct SatelliteVisibility {
  SatId sat;
  std::uint64_t rows = 0;  // epochs with this satellite above the cut-off, on the DSM
  std::uint64_t received = 0;
  std::uint64_t below_mask = 0;      // epochs predicted blocked
  std::uint64_t received_below = 0;  // received although predicted blocked (diffraction, NLOS)
  double cn0_sum_above = 0, cn0_sum_below = 0;
  std::uint64_t cn0_above = 0, cn0_below = 0;  // received rows with a C/N0 (the means' counts)
};

struct VisibilityResult {
  std::vector<VisibilityRow> rows;
  std::vector<SatelliteVisibility> satellites;
  std::size_t positions = 0;  // distinct receiver positions (one SEM each)
  std::size_t outside = 0;    // observations off the DSM
};

VisibilityResult predict_visibility(const raster::RasterSource& dsm,
                                    const std::vector<Observation>& observations,
                                    const kernels::SemSettings& settings,
                                    kernels::Backend& backend);

}  // namespace umbra::gnss

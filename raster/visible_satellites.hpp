#pragma once
// Satellites above a cell's elevation mask over a span of epochs, and the dilution of precision
// of that visible set: the "visible-satellite count at a time" of DESIGN.md.
#include <array>
#include <span>
#include <vector>

namespace umbra::raster {

// Satellite directions (grid azimuth, elevation in degrees) per epoch. One set serves every cell of
// a DSM: 10 km of baseline turns a direction by 0.03 deg at GNSS ranges.
struct SkyEpochs {
  std::vector<std::vector<std::array<double, 2>>> directions;
  double cutoff_deg = 5.0;  // satellites below it never count, whatever the mask
};

struct VisibleStats {
  float mean_count = 0;  // satellites above max(mask, cutoff), mean over the epochs
  float mean_gdop = 0;   // over the epochs with at least 4 visible satellites; NaN if none
  float mean_pdop = 0;
};

// mask[k] is the elevation mask at azimuth k * azimuth_step_deg; a satellite counts when its
// elevation is above the mask at the nearest azimuth.
VisibleStats visible_satellite_stats(std::span<const float> mask, double azimuth_step_deg,
                                     const SkyEpochs& sky);

}  // namespace umbra::raster

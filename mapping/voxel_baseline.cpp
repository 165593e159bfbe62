#include "mapping/voxel_baseline.hpp"

namespace umbra::mapping {

void set_voxel_readings(std::vector<FootprintEstimate>& estimates,
                        std::span<const voxel::FootprintHeight> roofs, double height_offset_m,
                        const FootprintSignals& signals) {
  std::vector<RoofReading> readings;
  for (const voxel::FootprintHeight& h : roofs)
    readings.push_back({h.height_m - height_offset_m, h.height_low_m - height_offset_m,
                        h.height_high_m - height_offset_m});
  set_external_readings(estimates, HeightMethod::voxel, readings, signals, 0);
}

}  // namespace umbra::mapping

#include "mapping/voxel_baseline.hpp"

#include <cmath>

#include "core/error.hpp"

namespace umbra::mapping {

void set_voxel_readings(std::vector<FootprintEstimate>& estimates,
                        std::span<const voxel::FootprintHeight> roofs, double height_offset_m,
                        const FootprintSignals& signals) {
  if (roofs.size() != estimates.size())
    fail("the voxel baseline read {} footprints, the estimates have {}", roofs.size(),
         estimates.size());
  std::vector<std::uint64_t> near(estimates.size(), 0);
  for (const Crossing& c : signals.crossings)
    near[c.footprint] +=
        std::abs(c.height_m - (roofs[c.footprint].height_m - height_offset_m)) <= 8.0;
  for (std::size_t f = 0; f < estimates.size(); ++f)
    for (MethodEstimate& m : estimates[f].methods) {
      if (m.method != HeightMethod::voxel) continue;
      m.signals = estimates[f].iinf;
      HeightReading& r = m.readings.at(0);
      if (!std::isfinite(roofs[f].height_m)) continue;
      r.roof_m = roofs[f].height_m - height_offset_m;
      r.low_m = roofs[f].height_low_m - height_offset_m;
      r.high_m = roofs[f].height_high_m - height_offset_m;
      r.i8 = near[f];
    }
}

}  // namespace umbra::mapping

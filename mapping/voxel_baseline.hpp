#pragma once
// The `voxel` method's readings (the Bayes-rule voxel baseline of seed 000's Table 1): each
// footprint's roof from voxel::footprint_roofs, moved into the footprints' height frame.
#include <span>
#include <vector>

#include "mapping/building_heights.hpp"
#include "mapping/footprint_signals.hpp"
#include "voxel/footprint_heights.hpp"

namespace umbra::mapping {

// `roofs[f]` for footprint f, in the observations' frame (ellipsoidal heights): the reading is
// that minus `height_offset_m`, its band the voxel band's; `signals` and `i8` count the
// footprint's crossings (every path that enters it, and those within 8 m of the roof).
void set_voxel_readings(std::vector<FootprintEstimate>& estimates,
                        std::span<const voxel::FootprintHeight> roofs, double height_offset_m,
                        const FootprintSignals& signals);

}  // namespace umbra::mapping

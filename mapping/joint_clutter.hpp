#pragma once
// Where the joint fit's clutter is (mapping/joint_roofs.hpp): the signals whose reported path
// passes below the top of something the footprints do not hold. The voxel map of the same
// signals (the voxel baseline's, voxel/footprint_roofs.hpp) is read as its height raster of
// LOD1 columns; a path is under clutter where it crosses a column lying at least `margin_m`
// outside every footprint lower than that column's top. Columns near a footprint are left out:
// with position error the map smears a building's own walls outwards, and they would explain
// away the very signals its roof blocks.
#include <cstdint>
#include <span>
#include <vector>

#include "gnss/map_observations.hpp"
#include "raster/footprint_geometry.hpp"
#include "voxel/height_raster.hpp"

namespace umbra::mapping {

// Per observation: 1 where its path passes under an outside column, else 0.
std::vector<std::uint8_t> paths_under_clutter(const gnss::MapObservations& obs,
                                              const voxel::HeightRaster& heights,
                                              std::span<const raster::PlanPolygon> footprints,
                                              double margin_m);

}  // namespace umbra::mapping

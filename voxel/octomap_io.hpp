#pragma once
// OctoMap files through liboctomap itself (the only place umbra includes OctoMap): .ot keeps
// every voxel's log-odds, .bt OctoMap's compact binary of occupied / free bits. Both are written
// to a temporary file and renamed into place.
#include <filesystem>

#include "voxel/voxel_map.hpp"

namespace umbra::voxel {

// True for a path ending in .bt or .ot.
bool is_octomap_path(const std::filesystem::path& path);

// Every known voxel of `map` as an OctoMap leaf at its key (the map must fit OctoMap's key
// range: MapVolume::fits_octomap), with the map's clamping as the tree's.
void write_octomap(const VoxelMap& map, const std::filesystem::path& path);

// The leaves of a .bt or .ot file (pruned nodes expanded to voxels) as known voxels of `map`,
// whose resolution must be the file's. Throws naming the file for anything else.
void read_octomap(const std::filesystem::path& path, VoxelMap& map);

}  // namespace umbra::voxel

#pragma once
// The `octomap` update rule (issue: voxel occupancy): OctoMap's inverse sensor model applied to
// whole GNSS rays — a ray classified free adds the miss log-odds to every voxel it crosses, one
// classified blocked adds the hit — clamped to OctoMap's thresholds after each addition, in
// float, in ray order: with the same rays the same values as liboctomap's updateNode, bit for
// bit. It is the naive per-voxel baseline that the noisy-OR rule corrects.
#include <cmath>
#include <span>

#include "kernels/voxel_common.h"
#include "voxel/brick_map.hpp"

namespace umbra::voxel {

// OctoMap's logodds(): computed in double, stored as float.
inline float octomap_logodds(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

struct OctomapParameters {
  // OctoMap's defaults: P(hit) 0.7, P(miss) 0.4, clamping at P 0.1192 and 0.971 (log-odds
  // -2.00001 and 3.51030, the "-2 and 3.5" of its documentation).
  float hit = octomap_logodds(0.7);
  float miss = octomap_logodds(0.4);
  float clamp_min = octomap_logodds(0.1192);
  float clamp_max = octomap_logodds(0.971);
};

// Adds `update` to every voxel of `keys` (creating unknown ones at 0), clamping each.
inline void add_along_ray(BrickMap& map, std::span<const VoxelKey> keys, float update,
                          const OctomapParameters& p) {
  for (const VoxelKey& k : keys) {
    float& v = map.touch(k);
    v = umbra_octomap_add(v, update, p.clamp_min, p.clamp_max);
  }
}

}  // namespace umbra::voxel

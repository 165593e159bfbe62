#pragma once
// OctoMap's conventions, reproduced exactly so that umbra's `octomap` update mode gives the voxel
// values of Debian's liboctomap bit for bit (tests/test_voxel.cpp checks against liboctomap):
// coordinates are float (octomap::point3d), key = floor(x / resolution) + 32768 computed with
// OctoMap's double reciprocal, and the ray traversal is its Amanatides-Woo DDA — start voxel in,
// end voxel out, ties broken towards z, then y, then x exactly as its comparisons do.
#include <array>
#include <cstdint>
#include <vector>

namespace umbra::voxel {

// A voxel key per axis: OctoMap's key where OctoMap has one (0 .. 65535), wider beyond it
// (umbra's maps are not limited to 65 536 voxels per axis).
using AxisKey = std::int32_t;
struct VoxelKey {
  AxisKey x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelKey&, const VoxelKey&) = default;
};

inline constexpr AxisKey kOctomapKeyOffset = 32768;  // OctoMap's tree_max_val at depth 16

class OctomapGrid {
 public:
  explicit OctomapGrid(double resolution)
      : resolution_(resolution), resolution_factor_(1.0 / resolution) {}
  double resolution() const { return resolution_; }

  AxisKey key(float coordinate) const;  // floor(x / res) + 32768, as OctoMap computes it
  VoxelKey key(const std::array<float, 3>& p) const { return {key(p[0]), key(p[1]), key(p[2])}; }
  double centre(AxisKey key) const;  // OctoMap's keyToCoord
  // True where OctoMap itself has the key (0 <= key < 65536 on every axis).
  static bool octomap_range(const VoxelKey& k);

  // The voxels a ray from `origin` to `end` crosses, in order: the origin's voxel first, the
  // end's voxel left out (OctoMap's computeRayKeys). Empty when both lie in one voxel.
  void ray_keys(const std::array<float, 3>& origin, const std::array<float, 3>& end,
                std::vector<VoxelKey>& keys) const;

 private:
  double resolution_;
  double resolution_factor_;
};

}  // namespace umbra::voxel

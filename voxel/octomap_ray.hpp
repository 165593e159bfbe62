#pragma once
// OctoMap's conventions, reproduced exactly so that umbra's `octomap` update mode gives the voxel
// values of Debian's liboctomap bit for bit (tests/test_voxel.cpp checks against liboctomap):
// coordinates are float (octomap::point3d), key = floor(x / resolution) + 32768 computed with
// OctoMap's double reciprocal, and the ray traversal is its Amanatides-Woo DDA — start voxel in,
// end voxel out, ties broken towards z, then y, then x exactly as its comparisons do.
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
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

// OctoMap's DDA as a cursor over the voxels of one ray (ray_keys is its whole walk): key() is
// the current voxel, next() steps to the following one and is false once the ray has ended.
// skip() resumes a walk where an earlier one stood after the given steps per axis, with the
// very doubles that walk held (each axis's t_max summed step by step in the same order), so a
// ray cut into pieces crosses exactly the voxels of the whole.
class OctomapRayWalk {
 public:
  using Steps = std::array<std::uint32_t, 3>;

  OctomapRayWalk(const OctomapGrid& grid, const std::array<float, 3>& origin,
                 const std::array<float, 3>& end) {
    const VoxelKey key_origin = grid.key(origin), key_end = grid.key(end);
    x_ = key_origin.x;
    y_ = key_origin.y;
    z_ = key_origin.z;
    target_ = key_end;
    empty_ = key_origin == key_end;
    if (empty_) return;
    // float maths where OctoMap's point3d is float, double where it is double.
    std::array<float, 3> direction{end[0] - origin[0], end[1] - origin[1], end[2] - origin[2]};
    const float length = std::sqrt(direction[0] * direction[0] + direction[1] * direction[1] +
                                   direction[2] * direction[2]);
    length_ = static_cast<double>(length);
    for (float& d : direction) d /= length;
    const double resolution = grid.resolution();
    const AxisKey current[3] = {x_, y_, z_};
    int step[3];
    double t_max[3], t_delta[3];
    for (int i = 0; i < 3; ++i) {
      step[i] = direction[i] > 0.0f ? 1 : direction[i] < 0.0f ? -1 : 0;
      if (step[i] != 0) {
        double border = grid.centre(current[i]);
        border += static_cast<float>(step[i] * resolution * 0.5);
        t_max[i] = (border - static_cast<double>(origin[i])) / static_cast<double>(direction[i]);
        t_delta[i] = resolution / std::fabs(static_cast<double>(direction[i]));
      } else {
        t_max[i] = std::numeric_limits<double>::max();
        t_delta[i] = std::numeric_limits<double>::max();
      }
    }
    step_x_ = step[0], step_y_ = step[1], step_z_ = step[2];
    t_x_ = t_max[0], t_y_ = t_max[1], t_z_ = t_max[2];
    d_x_ = t_delta[0], d_y_ = t_delta[1], d_z_ = t_delta[2];
  }

  // Origin and end in one voxel: the ray crosses none.
  bool empty() const { return empty_; }
  VoxelKey key() const { return {x_, y_, z_}; }
  // The axis of the last step (z on the first voxel).
  int last_axis() const { return last_axis_; }
  Steps steps() const { return {n_x_, n_y_, n_z_}; }

  bool next() {
    // OctoMap's choice, t0 < t1 ? (t0 < t2 ? x : z) : (t1 < t2 ? y : z), as selects rather
    // than branches (which way a ray steps next is a coin toss to a branch predictor), on
    // scalars that stay in registers.
    const bool c01 = t_x_ < t_y_;
    const bool sx = c01 & (t_x_ < t_z_);
    const bool sy = !c01 & (t_y_ < t_z_);
    const bool sz = !(sx | sy);
    x_ += sx ? step_x_ : 0;
    y_ += sy ? step_y_ : 0;
    z_ += sz ? step_z_ : 0;
    t_x_ = sx ? t_x_ + d_x_ : t_x_;
    t_y_ = sy ? t_y_ + d_y_ : t_y_;
    t_z_ = sz ? t_z_ + d_z_ : t_z_;
    n_x_ += sx;
    n_y_ += sy;
    n_z_ += sz;
    last_axis_ = sx ? 0 : sy ? 1 : 2;
    if (x_ == target_.x && y_ == target_.y && z_ == target_.z) return false;
    // Past the ray's length without meeting the end voxel (rounding): stop, as OctoMap does.
    return std::min(std::min(t_x_, t_y_), t_z_) <= length_;
  }

  // From a fresh walk: the state after `steps` (those of an earlier walk of the same ray).
  void skip(const Steps& steps) {
    for (std::uint32_t k = 0; k < steps[0]; ++k) t_x_ += d_x_;
    for (std::uint32_t k = 0; k < steps[1]; ++k) t_y_ += d_y_;
    for (std::uint32_t k = 0; k < steps[2]; ++k) t_z_ += d_z_;
    x_ += step_x_ * static_cast<AxisKey>(steps[0]);
    y_ += step_y_ * static_cast<AxisKey>(steps[1]);
    z_ += step_z_ * static_cast<AxisKey>(steps[2]);
    n_x_ += steps[0];
    n_y_ += steps[1];
    n_z_ += steps[2];
  }

 private:
  AxisKey x_ = 0, y_ = 0, z_ = 0;
  VoxelKey target_;
  int step_x_ = 0, step_y_ = 0, step_z_ = 0;
  double t_x_ = 0, t_y_ = 0, t_z_ = 0, d_x_ = 0, d_y_ = 0, d_z_ = 0;
  double length_ = 0;
  std::uint32_t n_x_ = 0, n_y_ = 0, n_z_ = 0;
  int last_axis_ = 2;
  bool empty_ = true;
};

}  // namespace umbra::voxel

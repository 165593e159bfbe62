#pragma once
// Where a voxel map lies: its box in a projected CRS, its resolution and the origin of its
// frame. Voxel keys are OctoMap's in that frame: key = floor((x - origin) / res) + 32768, in
// float, as OctoMap computes them (voxel/octomap_ray.hpp).
#include <array>
#include <optional>
#include <string>

namespace umbra::voxel {

struct Box3 {
  std::array<double, 3> min{}, max{};
  bool contains(const std::array<double, 3>& p) const {
    return p[0] >= min[0] && p[0] <= max[0] && p[1] >= min[1] && p[1] <= max[1] && p[2] >= min[2] &&
           p[2] <= max[2];
  }
};

struct MapVolume {
  Box3 bounds;  // in the CRS, metres
  double resolution = 1.0;
  std::array<double, 3> origin{};  // the map frame's origin in the CRS
  std::string crs_wkt;             // empty: an unreferenced local frame

  // The box in the map frame.
  Box3 local_bounds() const;
  // Refuses (naming `source`) a box that is empty or not finite, a resolution outside
  // [0.01, 100] m, more than 2^23 voxels from the origin on an axis (beyond the brick map's
  // keys), or coordinates whose float spacing in the map frame exceeds 1 % of the resolution.
  void validate(const std::string& source) const;
  // True when every voxel of the box has an OctoMap key (0..65535 per axis): .bt/.ot outputs.
  bool fits_octomap() const;
  // `--origin auto`: x and y at the box's centre rounded to 256 voxels (so that voxel columns
  // line up with a grid of that step), z at 0.
  void centre_origin();
};

// The segment of the ray p + t d (t >= 0) inside `box`: [t_enter, t_exit], or none.
std::optional<std::array<double, 2>> clip_ray(const std::array<double, 3>& p,
                                              const std::array<double, 3>& d, const Box3& box);

}  // namespace umbra::voxel

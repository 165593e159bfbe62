#include "voxel/map_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "voxel/octomap_ray.hpp"

namespace umbra::voxel {

Box3 MapVolume::local_bounds() const {
  Box3 b;
  for (int i = 0; i < 3; ++i) {
    b.min[i] = bounds.min[i] - origin[i];
    b.max[i] = bounds.max[i] - origin[i];
  }
  return b;
}

void MapVolume::validate(const std::string& source) const {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(bounds.min[i]) || !std::isfinite(bounds.max[i]) ||
        !(bounds.max[i] > bounds.min[i]) || !std::isfinite(origin[i]))
      fail("{}: the bounds must be finite with XMIN < XMAX, YMIN < YMAX and ZMIN < ZMAX", source);
  if (!(resolution >= 0.01 && resolution <= 100.0))
    fail("{}: --resolution {:g} m is outside 0.01..100 m", source, resolution);
  const Box3 local = local_bounds();
  const char* axis = "xyz";
  for (int i = 0; i < 3; ++i) {
    const double far = std::max(std::fabs(local.min[i]), std::fabs(local.max[i]));
    if (far / resolution >= double(1 << 23))
      fail(
          "{}: the map reaches {:.0f} m from its origin on {}, more than 2^23 voxels of {:g} m; "
          "move the origin into the area with --origin X,Y,Z (or --origin auto)",
          source, far, axis[i], resolution);
    // Float spacing at the far edge: keys and rays are float in the map frame (OctoMap's).
    const double spacing = std::nextafter(static_cast<float>(far), 1e30f) - static_cast<float>(far);
    if (spacing > 0.01 * resolution)
      fail(
          "{}: {:.0f} m from the origin a float coordinate resolves only {:g} m, too coarse for "
          "{:g} m voxels; move the origin into the area with --origin X,Y,Z (or --origin auto)",
          source, far, spacing, resolution);
  }
}

bool MapVolume::fits_octomap() const {
  const OctomapGrid grid(resolution);
  const Box3 local = local_bounds();
  return OctomapGrid::octomap_range(
             grid.key({static_cast<float>(local.min[0]), static_cast<float>(local.min[1]),
                       static_cast<float>(local.min[2])})) &&
         OctomapGrid::octomap_range(
             grid.key({static_cast<float>(local.max[0]), static_cast<float>(local.max[1]),
                       static_cast<float>(local.max[2])}));
}

std::optional<std::array<double, 2>> clip_ray(const std::array<double, 3>& p,
                                              const std::array<double, 3>& d, const Box3& box) {
  double enter = 0.0, exit = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0.0) {
      if (p[i] < box.min[i] || p[i] > box.max[i]) return std::nullopt;
      continue;
    }
    double t0 = (box.min[i] - p[i]) / d[i], t1 = (box.max[i] - p[i]) / d[i];
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    exit = std::min(exit, t1);
  }
  if (!(exit > enter)) return std::nullopt;
  return std::array<double, 2>{enter, exit};
}

void MapVolume::centre_origin() {
  const double step = 256.0 * resolution;
  for (std::size_t i = 0; i < 2; ++i)
    origin[i] = std::round(0.5 * (bounds.min[i] + bounds.max[i]) / step) * step;
  origin[2] = 0.0;
}

}  // namespace umbra::voxel

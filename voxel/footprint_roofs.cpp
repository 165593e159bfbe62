#include "voxel/footprint_roofs.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "voxel/height_raster.hpp"

namespace umbra::voxel {

void FootprintRoofSettings::validate() const {
  if (!(resolution_m >= 0.05 && resolution_m <= 20))
    fail("--voxel-resolution {:g} m must be 0.05 .. 20 m", resolution_m);
  if (!(margin_m >= 0 && margin_m <= 10000))
    fail("--voxel-margin {:g} m must be 0 .. 10000 m", margin_m);
  if (!(rise_m > 0 && rise_m <= 2000)) fail("--voxel-top {:g} m must be 0 .. 2000 m", rise_m);
  if (update.rule != UpdateRule::noisy_or) fail("the voxel baseline uses the noisy-or rule");
  update.validate();
}

FootprintRoofs footprint_roofs(const gnss::MapObservations& obs,
                               std::span<const raster::PlanPolygon> footprints,
                               const FootprintRoofSettings& settings, kernels::Backend& backend) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  if (footprints.empty())
    fail("the voxel map over the footprints (--method voxel, --clutter map): no footprints");
  if (obs.positions() == 0)
    fail("the voxel map over the footprints (--method voxel, --clutter map): no observations");
  constexpr double inf = std::numeric_limits<double>::infinity();
  const raster::PlanBox extent = raster::extent_of(footprints);
  Box3 box{{extent.xmin, extent.ymin, inf}, {extent.xmax, extent.ymax, -inf}};
  for (std::size_t i = 0; i < obs.positions(); ++i) {
    box.min[2] = std::min(box.min[2], obs.z[i]);
    box.max[2] = std::max(box.max[2], obs.z[i]);
  }
  for (std::size_t a = 0; a < 2; ++a) {
    box.min[a] -= settings.margin_m;
    box.max[a] += settings.margin_m;
  }
  box.min[2] -= 5.0;
  box.max[2] += settings.rise_m;

  FootprintRoofs out;
  out.volume.bounds = box;
  out.volume.resolution = settings.resolution_m;
  out.volume.crs_wkt = obs.crs_wkt;
  out.volume.centre_origin();
  out.volume.validate("--method voxel");
  VoxelMap map;
  map.volume = out.volume;
  ColumnEvidence evidence;
  evidence.reset(map);  // refuses a box of too many columns before any work
  const RaySet set = rays_from_observations(obs, out.volume, settings.sensor, PositionSampling{});
  if (set.rays.empty())
    fail(
        "the voxel map over the footprints (--method voxel, --clutter map): no observation's "
        "ray crosses the footprints' box ({:.1f}, {:.1f} .. "
        "{:.1f}, {:.1f})",
        box.min[0], box.min[1], box.max[0], box.max[1]);

  {
    Progress progress("voxel baseline",
                      set.rays.size() * static_cast<std::uint64_t>(settings.update.passes));
    accumulate_rays(map, set.rays, settings.update, backend.get<kernels::VoxelRayKernel>(),
                    &evidence, &progress);
    progress.finish();
  }
  out.heights = height_raster(map, evidence, settings.update.initial_log_odds());
  out.roofs = footprint_heights(out.heights, footprints);
  out.rays = set.rays.size();
  out.voxels = map.known_voxels();
  out.seconds = seconds_since(start);
  return out;
}

}  // namespace umbra::voxel

#pragma once
// The kernel families. Each has one small interface in kernels/ (SemKernel in sem_kernel.hpp;
// VoxelRayKernel in voxel_ray_kernel.hpp; FootprintRayKernel in footprint_ray_kernel.hpp; next:
// shadow-matching scores) and a static kFamily; a backend implements the families it
// has and returns none for the others (Backend::find), so that a new family never forces every
// backend to be written at once.
#include <string_view>

namespace umbra::kernels {

enum class KernelFamily { sem, voxel_rays, footprint_rays };

inline std::string_view family_name(KernelFamily family) {
  switch (family) {
    case KernelFamily::sem:
      return "sem";
    case KernelFamily::voxel_rays:
      return "voxel_rays";
    case KernelFamily::footprint_rays:
      return "footprint_rays";
  }
  return "?";
}

// Every family, for `umbra bench` and the tests to iterate.
inline constexpr KernelFamily kAllFamilies[] = {KernelFamily::sem, KernelFamily::voxel_rays,
                                                KernelFamily::footprint_rays};

}  // namespace umbra::kernels

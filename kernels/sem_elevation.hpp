#pragma once
// tan(mask) -> mask elevation in degrees. Every backend returns its best tangents to the host
// and converts them here, so the masks agree bit for bit: GLSL's atan is allowed 4096 ulp of
// error on a Vulkan device, the host's is the same function for every backend.
#include <cmath>

#include "core/angles.hpp"

namespace umbra::kernels {

inline float elevation_deg_from_tangent(float tangent) {
  return static_cast<float>(rad_to_deg(std::atan(tangent)));
}

}  // namespace umbra::kernels

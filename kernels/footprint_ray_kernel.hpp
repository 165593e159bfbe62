#pragma once
// The footprint crossing family: for each horizontal signal path (a receiver and the satellite's
// azimuth, in plan), the footprints it enters within a distance, nearest first, with the
// distance and the perimeter position of the crossing (the x of the 3D-mapping paper's composite
// images), or that the receiver stands inside one. Coordinates are floats in a local frame (the
// caller subtracts an origin near the footprints). The maths is kernels/footprint_rays_common.h;
// the CPU implementation is the reference and the Vulkan one gives the same bits
// (tests/test_heights_parity.cpp).
#include <cstdint>
#include <span>

#include "kernels/footprint_rays_common.h"
#include "kernels/kernel_family.hpp"

namespace umbra::kernels {

struct FootprintEdges {
  std::span<const float> boxes;               // 4 per footprint: xmin, ymin, xmax, ymax
  std::span<const std::uint32_t> edge_first;  // footprints + 1 offsets, in edges
  std::span<const float> edges;               // kFootprintEdgeFloats per edge
  std::size_t footprints() const { return edge_first.empty() ? 0 : edge_first.size() - 1; }
};

// Per path, kFootprintRayCapacity slots (path * capacity + k), the first min(count, capacity)
// filled, nearest first (equal distances: lower footprint index first).
struct FootprintCrossings {
  std::span<std::uint32_t> count;      // per path: footprints entered (or stood in)
  std::span<std::uint32_t> footprint;  // footprint index
  std::span<float> distance;           // m from the receiver; 0 inside
  std::span<float> perimeter;          // m along the ring from its first vertex, over the
                                       // rings in order; kFootprintInside inside
};

class FootprintRayKernel {
 public:
  static constexpr KernelFamily kFamily = KernelFamily::footprint_rays;
  virtual ~FootprintRayKernel() = default;
  // `paths`: kFootprintPathFloats per path.
  virtual void cross(const FootprintEdges& footprints, std::span<const float> paths,
                     const FootprintCrossings& out) = 0;
};

}  // namespace umbra::kernels

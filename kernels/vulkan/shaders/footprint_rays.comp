#version 450
// Footprint crossings on the GPU: one invocation per path, the CPU's loop (kernels/cpu/
// footprint_rays.cpp) over the maths of kernels/footprint_rays_common.h, so the kept crossings
// are the CPU's bit for bit.
#extension GL_GOOGLE_include_directive : require
#include "kernels/footprint_rays_common.h"

layout(local_size_x = 64) in;
layout(push_constant) uniform Push { uint paths; uint footprints; } p;
layout(std430, binding = 0) readonly buffer Boxes { float boxes[]; };
layout(std430, binding = 1) readonly buffer EdgeFirst { uint edge_first[]; };
layout(std430, binding = 2) readonly buffer Edges { float edges[]; };
layout(std430, binding = 3) readonly buffer Paths { float paths[]; };
layout(std430, binding = 4) writeonly buffer Count { uint count[]; };
layout(std430, binding = 5) buffer Footprint { uint footprint[]; };
layout(std430, binding = 6) buffer Distance { float distance[]; };
layout(std430, binding = 7) buffer Perimeter { float perimeter[]; };

void keep_nearest(uint base, uint kept, uint f, float d, float per) {
  uint k = kept < kFootprintRayCapacity ? kept : kFootprintRayCapacity;
  if (k == kFootprintRayCapacity && !(d < distance[base + k - 1])) return;
  if (k == kFootprintRayCapacity) --k;
  while (k > 0 && d < distance[base + k - 1]) {
    footprint[base + k] = footprint[base + k - 1];
    distance[base + k] = distance[base + k - 1];
    perimeter[base + k] = perimeter[base + k - 1];
    --k;
  }
  footprint[base + k] = f;
  distance[base + k] = d;
  perimeter[base + k] = per;
}

void main() {
  const uint r = gl_GlobalInvocationID.x;
  if (r >= p.paths) return;
  const uint at = r * kFootprintPathFloats;
  const float px = paths[at], py = paths[at + 1], sx = paths[at + 2], sy = paths[at + 3];
  const float max_t = paths[at + 4];
  const uint base = r * kFootprintRayCapacity;
  uint kept = 0;
  for (uint i = 0; i < p.footprints; ++i) {
    if (!umbra_path_meets_box(px, py, sx, sy, max_t, boxes[4 * i], boxes[4 * i + 1],
                              boxes[4 * i + 2], boxes[4 * i + 3]))
      continue;
    uint crossings = 0;
    float nearest = 0.0f;
    precise float along = 0.0f;
    for (uint e = edge_first[i]; e < edge_first[i + 1]; ++e) {
      const uint o = e * kFootprintEdgeFloats;
      const UmbraEdgeCrossing c =
          umbra_edge_crossing(px, py, sx, sy, edges[o], edges[o + 1], edges[o + 2], edges[o + 3]);
      if (c.crosses == 0) continue;
      if (crossings == 0 || c.t < nearest) {
        nearest = c.t;
        along = edges[o + 4] + c.s * edges[o + 5];
      }
      ++crossings;
    }
    if (crossings % 2 == 1) {
      keep_nearest(base, kept, i, 0.0f, kFootprintInside);
      ++kept;
    } else if (crossings > 0 && nearest <= max_t) {
      keep_nearest(base, kept, i, nearest, along);
      ++kept;
    }
  }
  count[r] = kept;
}

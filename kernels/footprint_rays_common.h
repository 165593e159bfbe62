#ifndef UMBRA_KERNELS_FOOTPRINT_RAYS_COMMON_H
#define UMBRA_KERNELS_FOOTPRINT_RAYS_COMMON_H
// Horizontal signal paths against building footprints in plan, shared by every backend (C++ and
// GLSL, like voxel_common.h): only +, -, *, / and comparisons on floats, `precise` so that no
// device fuses them, so the CPU and a Vulkan device find the same crossings bit for bit.
//
// A path starts at the receiver p and runs along d = (sin az, cos az). An edge a -> b crosses the
// path's line when a and b lie on opposite sides of it (half-open: a point on the line counts as
// the negative side, so a path through a vertex crosses exactly one of its two edges); it crosses
// the path when the crossing lies ahead (t >= 0). An odd number of crossings over all of a
// footprint's rings means the receiver stands inside it (even-odd rule, holes count out); else
// the nearest crossing is where the path enters the footprint.

#include "kernels/glsl_prelude.h"

// The crossings kept per path, nearest first (a path may enter more footprints; they are
// counted, not kept).
UMBRA_CONSTANT(UMBRA_U32, kFootprintRayCapacity, 16u)
// Floats per edge: ax, ay, bx, by, the perimeter position of a along its ring, the edge length.
UMBRA_CONSTANT(UMBRA_U32, kFootprintEdgeFloats, 6u)
// Floats per path: x, y, sin az, cos az, the longest distance worth keeping.
UMBRA_CONSTANT(UMBRA_U32, kFootprintPathFloats, 5u)
// The perimeter position reported for a footprint the receiver stands inside.
UMBRA_CONSTANT(float, kFootprintInside, -1.0f)

// Where an edge crosses a path: `crosses` 0 or 1, `t` the distance along the path, `s` the
// fraction along the edge.
struct UmbraEdgeCrossing {
  UMBRA_I32 crosses;
  float t;
  float s;
};

UMBRA_INLINE UmbraEdgeCrossing umbra_edge_crossing(float px, float py, float sx, float sy, float ax,
                                                   float ay, float bx, float by) {
  UmbraEdgeCrossing c;
  c.crosses = 0;
  c.t = 0.0f;
  c.s = 0.0f;
  UMBRA_PRECISE float side_a = sx * (ay - py) - sy * (ax - px);
  UMBRA_PRECISE float side_b = sx * (by - py) - sy * (bx - px);
  if ((side_a > 0.0f) == (side_b > 0.0f)) return c;
  UMBRA_PRECISE float s = side_a / (side_a - side_b);
  UMBRA_PRECISE float qx = ax + s * (bx - ax);
  UMBRA_PRECISE float qy = ay + s * (by - ay);
  UMBRA_PRECISE float t = sx * (qx - px) + sy * (qy - py);
  if (t < 0.0f) return c;
  c.crosses = 1;
  c.t = t;
  c.s = s;
  return c;
}

// A stretch [lo, hi] of a path (metres from the receiver); empty when lo > hi.
struct UmbraPathSpan {
  float lo;
  float hi;
};

// The part of `span` where the path's coordinate p + t d lies in [a0, a1] (one slab of a box).
UMBRA_INLINE UmbraPathSpan umbra_clip_to_slab(UmbraPathSpan span, float p, float d, float a0,
                                              float a1) {
  if (d == 0.0f) {
    if (p < a0 || p > a1) span.hi = span.lo - 1.0f;
    return span;
  }
  UMBRA_PRECISE float a = (a0 - p) / d;
  UMBRA_PRECISE float b = (a1 - p) / d;
  UMBRA_PRECISE float enter = a < b ? a : b;
  UMBRA_PRECISE float leave = a < b ? b : a;
  span.lo = span.lo < enter ? enter : span.lo;
  span.hi = leave < span.hi ? leave : span.hi;
  return span;
}

// Whether the path's first `max_t` metres can reach the box [x0, x1] x [y0, y1] (slab test).
UMBRA_INLINE bool umbra_path_meets_box(float px, float py, float sx, float sy, float max_t,
                                       float x0, float y0, float x1, float y1) {
  UmbraPathSpan span;
  span.lo = 0.0f;
  span.hi = max_t;
  span = umbra_clip_to_slab(span, px, sx, x0, x1);
  span = umbra_clip_to_slab(span, py, sy, y0, y1);
  return span.lo <= span.hi;
}

#endif  // UMBRA_KERNELS_FOOTPRINT_RAYS_COMMON_H

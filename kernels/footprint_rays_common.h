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

// Whether the path's first `max_t` metres can reach the box [x0, x1] x [y0, y1] (slab test).
UMBRA_INLINE bool umbra_path_meets_box(float px, float py, float sx, float sy, float max_t,
                                       float x0, float y0, float x1, float y1) {
  UMBRA_PRECISE float lo = 0.0f;
  UMBRA_PRECISE float hi = max_t;
  if (sx == 0.0f) {
    if (px < x0 || px > x1) return false;
  } else {
    UMBRA_PRECISE float a = (x0 - px) / sx;
    UMBRA_PRECISE float b = (x1 - px) / sx;
    lo = a < b ? (lo < a ? a : lo) : (lo < b ? b : lo);
    hi = a < b ? (b < hi ? b : hi) : (a < hi ? a : hi);
  }
  if (sy == 0.0f) {
    if (py < y0 || py > y1) return false;
  } else {
    UMBRA_PRECISE float a = (y0 - py) / sy;
    UMBRA_PRECISE float b = (y1 - py) / sy;
    lo = a < b ? (lo < a ? a : lo) : (lo < b ? b : lo);
    hi = a < b ? (b < hi ? b : hi) : (a < hi ? a : hi);
  }
  return lo <= hi;
}

#endif  // UMBRA_KERNELS_FOOTPRINT_RAYS_COMMON_H

#ifndef UMBRA_KERNELS_SEM_COMMON_H
#define UMBRA_KERNELS_SEM_COMMON_H
// Per-element SEM maths shared by every backend: compiled as C++ by the CPU backend and as GLSL
// by the Vulkan shaders (glslc -DUMBRA_GLSL), so the two cannot drift. Kept to the subset both
// languages read the same way: functional casts, no references, no templates.
//
// The march visits checkpoint k (k = 1, 2, ...) of a ray at (major, minor) grid offsets
// (k, round_half_away(k * slope)) (the paper's eq. 2: one checkpoint per row or column of the
// major axis) and scores it by tan(EL) = (h - h0) / D (eqs. 3-5). Every distance, exact or a
// bound, goes through umbra_inverse_distance() so that the pyramid bounds and the checkpoints are
// rounded the same way: that is what makes early termination bit-identical to the naive march.
// Tangents are float32: the DSM is float32, a float tangent resolves far finer than any DSM
// (relative 6e-8), eight of them fill one AVX2 register, and GPUs compute in float. The float
// operations below are single IEEE multiplies and subtractions, correctly rounded on every
// conforming Vulkan device; `precise` keeps a shader compiler from fusing or reordering them.

#include "kernels/glsl_prelude.h"

#ifndef UMBRA_GLSL
// Host-side only: ray tables and inverse distances are built in double on the host and uploaded.

// Rounds half away from zero, so round(-x) == -round(x): a mirrored or 90°-rotated ray visits
// the mirrored cells.
inline double umbra_round_half_away(double x) {
  return x < 0.0 ? -floor(-x + 0.5) : floor(x + 0.5);
}

// 1 / horizontal distance (1/m) from a target cell centre to a cell centre offset by
// (d_col, d_row) cells, with cells cell_w_m wide and cell_h_m high (eq. 3 for square cells),
// computed in double and rounded once to float. Monotone non-increasing in |d_col| and |d_row|.
inline float umbra_inverse_distance(double d_col, double d_row, double cell_w_m, double cell_h_m) {
  const double dx = d_col * cell_w_m;
  const double dy = d_row * cell_h_m;
  return float(1.0 / sqrt(dx * dx + dy * dy));
}

// Observer height above the datum: the target's DSM height plus the antenna height, added in
// double and rounded once (the settings hold the antenna height as a double).
inline float umbra_observer_height(float ground, double antenna_height_m) {
  return float(double(ground) + antenna_height_m);
}
#endif

// tan(EL) of a checkpoint of height h seen from observer height h0 (eqs. 4-5 before the atan).
UMBRA_INLINE float umbra_elevation_tangent(float h, float h0, float inverse_distance) {
  UMBRA_PRECISE float rise = h - h0;
  UMBRA_PRECISE float tangent = rise * inverse_distance;
  return tangent;
}

// Upper bound of umbra_elevation_tangent() over cells with height <= h_max whose inverse
// distances lie in [inv_far, inv_near]. Exact under floating-point rounding because every
// operation used is monotone.
UMBRA_INLINE float umbra_tangent_bound(float h_max, float h0, float inv_near, float inv_far) {
  UMBRA_PRECISE float rise = h_max - h0;
  UMBRA_PRECISE float bound = rise >= 0.0f ? rise * inv_near : rise * inv_far;
  return bound;
}

#endif

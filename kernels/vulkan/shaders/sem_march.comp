#version 450
// SEM march on the GPU: one invocation per (target, azimuth), the same checkpoints, the same
// float maths (kernels/sem_common.h) and the same exact max-pyramid early termination as the CPU
// backend, so the best tangent is bit-identical. The host turns tangents into degrees.
#extension GL_GOOGLE_include_directive : require
#include "kernels/pyramid_walk_common.h"
#include "kernels/sem_common.h"
#include "kernels/vulkan/sem_gpu_layout.h"

layout(local_size_x_id = UMBRA_SEM_SPEC_WORKGROUP) in;
layout(constant_id = UMBRA_SEM_SPEC_AZIMUTHS) const uint kAzimuths = 1;
// Also the masking checkpoint and the nodata count (point mode's JSON): a full march.
layout(constant_id = UMBRA_SEM_SPEC_EXTRAS) const bool kExtras = false;

layout(push_constant) uniform Push { SemParams p; };
layout(std430, binding = 0) readonly buffer Heights { float heights[]; };  // nodata: -infinity
layout(std430, binding = 1) readonly buffer Checkpoints { SemCheckpoint checkpoints[]; };
layout(std430, binding = 2) readonly buffer RayLengths { int ray_length[]; };
layout(std430, binding = 3) readonly buffer Targets { SemTarget targets[]; };
layout(std430, binding = 4) readonly buffer Pyramid { float pyramid[]; };
layout(std430, binding = 5) readonly buffer Levels { SemPyramidLevel levels[]; };
// Azimuth-major (azimuth * target_count + target): neighbouring invocations write neighbours.
layout(std430, binding = 6) writeonly buffer Tangents { float best_tangent[]; };
layout(std430, binding = 7) writeonly buffer Extras { uvec2 extras[]; };  // (argmax k, nodata)


float negative_infinity() { return uintBitsToFloat(0xff800000u); }

float height_at(int row, int col) {
  return heights[uint(row) * uint(p.grid_width) + uint(col)];
}

// First checkpoint index k >= 1 outside the grid, or length + 1. Row and column offsets are
// monotone along a ray, so the inside checkpoints are a prefix and a bisection finds its end.
int first_outside(uint base, uint azimuth, int row, int col) {
  int lo = 1;
  int hi = ray_length[azimuth] + 1;
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    const SemCheckpoint c = checkpoints[base + uint(mid)];
    const int r = row + c.d_row;
    const int q = col + c.d_col;
    if (r >= 0 && r < p.grid_height && q >= 0 && q < p.grid_width)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo;
}

float march(uint base, int row, int col, float h0, int k0, int k1, float best) {
  for (int k = k0; k < k1; ++k) {
    const SemCheckpoint c = checkpoints[base + uint(k)];
    const float t =
        umbra_elevation_tangent(height_at(row + c.d_row, col + c.d_col), h0, c.inverse_distance);
    if (t > best) best = t;
  }
  return best;
}

float box_max(int level, int row0, int row1, int col0, int col1) {
  const SemPyramidLevel l = levels[level - 1];
  float m = negative_infinity();
  for (int br = row0 >> level; br <= (row1 >> level); ++br)
    for (int bc = col0 >> level; bc <= (col1 >> level); ++bc)
      m = max(m, pyramid[l.offset + uint(br * l.width + bc)]);
  return m;
}

// The CPU's pyramid_walk for one target.
float pyramid_march(uint base, int row, int col, float h0, int end) {
  float best = negative_infinity();
  const int top = p.pyramid_levels;
  const int first_level = min(kFirstLevel, top);
  int level = first_level;
  int backoff = 1;
  int k = 1;
  const float inv_end = checkpoints[base + uint(end - 1)].inverse_distance;
  while (k < end) {
    const SemCheckpoint near = checkpoints[base + uint(k)];
    if (umbra_tangent_bound(p.global_max, h0, near.inverse_distance, inv_end) <= best)
      return best;
    const int last = min(k + (1 << level), end) - 1;
    if (level > 0) {
      const SemCheckpoint far = checkpoints[base + uint(last)];
      const float chunk_max =
          box_max(level, row + min(near.d_row, far.d_row), row + max(near.d_row, far.d_row),
                  col + min(near.d_col, far.d_col), col + max(near.d_col, far.d_col));
      if (umbra_tangent_bound(chunk_max, h0, near.inverse_distance, far.inverse_distance) <=
          best) {
        k = last + 1;
        level = min(level + 1, top);
        backoff = 1;
        continue;
      }
      if (level > first_level) {
        --level;
        continue;
      }
    }
    const int stop = min(k + (backoff << level), end);
    best = march(base, row, col, h0, k, stop, best);
    k = stop;
    backoff = min(2 * backoff, kMaxBackoff);
  }
  return best;
}

void main() {
  const uint t = gl_GlobalInvocationID.x;
  if (t >= p.target_count) return;
  const uint azimuth = p.first_azimuth + gl_GlobalInvocationID.y;
  if (azimuth >= kAzimuths) return;
  const SemTarget target = targets[t];
  const uint base = azimuth * p.ray_stride;
  const int end = first_outside(base, azimuth, target.row, target.col);
  const uint out_index = azimuth * p.target_count + t;
  float best = negative_infinity();
  if (kExtras) {
    uint best_k = 0u;
    uint nodata = 0u;
    for (int k = 1; k < end; ++k) {
      const SemCheckpoint c = checkpoints[base + uint(k)];
      const float h = height_at(target.row + c.d_row, target.col + c.d_col);
      if (h == negative_infinity()) ++nodata;
      const float tangent = umbra_elevation_tangent(h, target.observer_height, c.inverse_distance);
      if (tangent > best) {
        best = tangent;
        best_k = uint(k);
      }
    }
    extras[out_index] = uvec2(best_k, nodata);
  } else if (p.pyramid_levels > 0) {
    best = pyramid_march(base, target.row, target.col, target.observer_height, end);
  } else {
    best = march(base, target.row, target.col, target.observer_height, 1, end, best);
  }
  best_tangent[out_index] = best;
}

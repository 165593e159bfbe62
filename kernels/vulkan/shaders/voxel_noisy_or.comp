#version 450
// Noisy-OR deltas on the GPU: one invocation per ray, the CPU's maths (kernels/voxel_common.h)
// and fixed-point sums, so every incidence's fixed-point delta is the CPU's bit for bit. The
// host sums them per voxel (integers: any order). Mode 0 does a batch at once; mode 1 stops
// after the rays' sums (the host completes them with other processes' parts) and mode 2 goes
// on from the completed sums.
#extension GL_GOOGLE_include_directive : require
#include "kernels/voxel_common.h"

layout(local_size_x = 64) in;
layout(push_constant) uniform Push {
  uint rays;
  uint mode;
} p;
layout(std430, binding = 0) readonly buffer RayFirst { uint ray_first[]; };
layout(std430, binding = 1) readonly buffer Slots { uint slots[]; };
layout(std430, binding = 2) readonly buffer Belief { float belief[]; };
layout(std430, binding = 3) readonly buffer RatioMinusOne { float ratio_minus_one[]; };
layout(std430, binding = 4) readonly buffer Weight { float weight[]; };
// Per incidence: the voxel's fixed-point softplus between the two halves, then its delta.
layout(std430, binding = 5) buffer IncidenceDelta { int incidence_delta[]; };
layout(std430, binding = 6) buffer RaySum { uint ray_sum[]; };

void main() {
  const uint r = gl_GlobalInvocationID.x;
  if (r >= p.rays) return;
  const uint first = ray_first[r], last = ray_first[r + 1];
  uint sum = 0u;
  if (p.mode != 2u) {
    for (uint i = first; i < last; ++i) {
      const uint s = umbra_softplus_fixed(belief[slots[i]]);
      incidence_delta[i] = int(s);
      sum = umbra_ray_sum_add(sum, s);
    }
    if (p.mode == 1u) {
      ray_sum[r] = sum;
      return;
    }
  } else {
    sum = ray_sum[r];
  }
  const float ratio = ratio_minus_one[r], w = weight[r];
  for (uint i = first; i < last; ++i)
    incidence_delta[i] = umbra_noisy_or_delta_fixed(sum, uint(incidence_delta[i]), ratio, w);
}

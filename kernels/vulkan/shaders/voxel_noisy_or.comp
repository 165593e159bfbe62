#version 450
// Noisy-OR deltas on the GPU: one invocation per ray, the CPU's maths (kernels/voxel_common.h)
// and summation order, so every incidence's fixed-point delta is the CPU's bit for bit. The
// host sums them per voxel (integers: any order).
#extension GL_GOOGLE_include_directive : require
#include "kernels/voxel_common.h"

layout(local_size_x = 64) in;
layout(push_constant) uniform Push { uint rays; } p;
layout(std430, binding = 0) readonly buffer RayFirst { uint ray_first[]; };
layout(std430, binding = 1) readonly buffer Slots { uint slots[]; };
layout(std430, binding = 2) readonly buffer Belief { float belief[]; };
layout(std430, binding = 3) readonly buffer RatioMinusOne { float ratio_minus_one[]; };
layout(std430, binding = 4) readonly buffer Weight { float weight[]; };
// Per incidence: the voxel's softplus (as bits) between the two loops, then its delta.
layout(std430, binding = 5) buffer IncidenceDelta { int incidence_delta[]; };

void main() {
  const uint r = gl_GlobalInvocationID.x;
  if (r >= p.rays) return;
  const uint first = ray_first[r], last = ray_first[r + 1];
  precise float sum = 0.0f;
  for (uint i = first; i < last; ++i) {
    precise float s = umbra_softplus(belief[slots[i]]);
    incidence_delta[i] = floatBitsToInt(s);
    sum = sum + s;
  }
  const float ratio = ratio_minus_one[r], w = weight[r];
  for (uint i = first; i < last; ++i) {
    precise float others = sum - intBitsToFloat(incidence_delta[i]);
    incidence_delta[i] = umbra_noisy_or_delta(others, ratio, w);
  }
}

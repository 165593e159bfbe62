#version 450
// OctoMap's ordered, clamped update on the GPU: one invocation per voxel, its rays' updates in
// ray order (the host lists them so), float additions as on the CPU: the same bits.
#extension GL_GOOGLE_include_directive : require
#include "kernels/voxel_common.h"
layout(local_size_x = 64) in;
layout(push_constant) uniform Push {
  uint slots;
  float clamp_min;
  float clamp_max;
} p;
layout(std430, binding = 0) readonly buffer SlotFirst { uint slot_first[]; };
layout(std430, binding = 1) readonly buffer EntryRay { uint entry_ray[]; };
layout(std430, binding = 2) readonly buffer Update { float update[]; };
layout(std430, binding = 3) buffer Belief { float belief[]; };

void main() {
  const uint u = gl_GlobalInvocationID.x;
  if (u >= p.slots) return;
  precise float v = belief[u];
  for (uint i = slot_first[u]; i < slot_first[u + 1]; ++i)
    v = umbra_octomap_add(v, update[entry_ray[i]], p.clamp_min, p.clamp_max);
  belief[u] = v;
}

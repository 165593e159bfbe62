#version 450
// OctoMap's ordered, clamped update on the GPU: one invocation per voxel, its rays' updates in
// ray order (the host lists them so), float additions as on the CPU: the same bits.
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
  for (uint i = slot_first[u]; i < slot_first[u + 1]; ++i) {
    v = v + update[entry_ray[i]];
    if (v < p.clamp_min)
      v = p.clamp_min;
    else if (v > p.clamp_max)
      v = p.clamp_max;
  }
  belief[u] = v;
}

#version 450
// A test of gpu::Commands: adds the push constant to every value of the buffer.
layout(local_size_x = 64) in;
layout(push_constant) uniform Push { uint count; uint add; } p;
layout(std430, binding = 0) buffer Values { uint values[]; };

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i < p.count) values[i] += p.add;
}

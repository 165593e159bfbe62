#ifndef UMBRA_KERNELS_VOXEL_COMMON_H
#define UMBRA_KERNELS_VOXEL_COMMON_H
// Per-ray voxel maths shared by every backend (C++ and GLSL, like sem_common.h), written so that
// the CPU and a Vulkan device compute the same bits: only +, -, * (correctly rounded in IEEE and
// in Vulkan; `precise` forbids fusing them), floor, min/max and bit casts. exp2 and log2 are
// polynomials here, because the libraries' exp and log (and a GPU's) differ in the last bits.
//
// The noisy-OR update (DESIGN.md): a ray is blocked iff at least one voxel on it is occupied.
// With log-odds l_j of the ray's voxels, s_j = log(1 + e^l_j) = -log(1 - q_j) and S = sum s_j,
// F_-k = exp(-(S - s_k)) is the chance that every other voxel is free, and the exact marginal
// update of voxel k for a ray with likelihood ratio r = P(z | free) / P(z | blocked) is
//   delta_k = log L_B - log(L_F F_-k + L_B (1 - F_-k)) = -log(1 + (r - 1) F_-k).
// Deltas leave as fixed-point integers (kVoxelFixedOne per unit of log-odds), so that summing
// them is exact and independent of order, thread count and backend. S is a fixed-point sum too
// (kVoxelSumOne): the parts of one ray that several processes hold sum to the whole ray's S
// exactly (voxel/ranks.hpp), whatever the order.

#include "kernels/glsl_prelude.h"

#ifdef UMBRA_GLSL
#define umbra_bits_to_float intBitsToFloat
#define umbra_float_to_bits floatBitsToInt
#define umbra_floorf floor
#define umbra_round_even roundEven
#define umbra_minf min
#define umbra_maxf max
#else
#include <bit>
inline float umbra_bits_to_float(std::int32_t bits) { return std::bit_cast<float>(bits); }
inline std::int32_t umbra_float_to_bits(float x) { return std::bit_cast<std::int32_t>(x); }
inline float umbra_floorf(float x) { return floorf(x); }
// nearbyint in the default rounding mode rounds half to even, as GLSL's roundEven.
inline float umbra_round_even(float x) { return nearbyintf(x); }
inline float umbra_minf(float a, float b) { return b < a ? b : a; }
inline float umbra_maxf(float a, float b) { return a < b ? b : a; }
#endif

UMBRA_CONSTANT(float, kVoxelFixedOne, 65536.0f)  // fixed-point units per unit of log-odds
UMBRA_CONSTANT(float, kVoxelMaxDelta, 16.0f)     // one ray moves a voxel by at most this
// A ray's softplus sum S is fixed point too, at 2^24 units per unit of log-odds: one voxel adds
// at most 2^28 (its log-odds clamped to at most 15) and the sum saturates at 2^31 (128
// log-odds, where F_-k is 0 in float long before), so it never wraps in 32 bits.
UMBRA_CONSTANT(float, kVoxelSumOne, 16777216.0f)
UMBRA_CONSTANT(UMBRA_U32, kVoxelRaySumCap, 2147483648u)
UMBRA_CONSTANT(float, kUmbraLn2, 0.693147180559945f)
UMBRA_CONSTANT(float, kUmbraLog2e, 1.44269504088896f)

// OctoMap's update of one voxel by one ray: the ray's log-odds change added, then clamped to
// [lo, hi], in float (liboctomap's updateNodeLogOdds), so every backend gives liboctomap's bits.
UMBRA_INLINE float umbra_octomap_add(float v, float update, float lo, float hi) {
  UMBRA_PRECISE float sum = v + update;
  if (sum < lo) return lo;
  if (sum > hi) return hi;
  return sum;
}

// 2^x for x clamped to [-60, 60]; relative error < 2e-7 (Taylor series of e^(f ln 2), f in [0, 1)).
UMBRA_INLINE float umbra_exp2(float x) {
  UMBRA_PRECISE float c = umbra_minf(umbra_maxf(x, -60.0f), 60.0f);
  UMBRA_PRECISE float n = umbra_floorf(c);
  UMBRA_PRECISE float f = c - n;  // exact
  UMBRA_PRECISE float p = 1.01780860e-7f;
  p = p * f + 1.32154867e-6f;
  p = p * f + 1.52527338e-5f;
  p = p * f + 1.54035304e-4f;
  p = p * f + 1.33335581e-3f;
  p = p * f + 9.61812911e-3f;
  p = p * f + 5.55041087e-2f;
  p = p * f + 2.40226507e-1f;
  p = p * f + 6.93147181e-1f;
  p = p * f + 1.0f;
  return p * umbra_bits_to_float((UMBRA_I32(n) + 127) << 23);  // exact scaling by 2^n
}

// log2(x) for a positive normal x; absolute error < 3e-7.
UMBRA_INLINE float umbra_log2(float x) {
  UMBRA_I32 bits = umbra_float_to_bits(x);
  UMBRA_I32 e = ((bits >> 23) & 255) - 127;
  UMBRA_PRECISE float m = umbra_bits_to_float((bits & 8388607) | 1065353216);  // [1, 2)
  if (m > 1.41421356f) {
    m = m * 0.5f;
    e = e + 1;
  }
  UMBRA_PRECISE float u = m - 1.0f;  // exact (Sterbenz), in [-0.293, 0.415)
  // ln(1 + u) by its series to u^18, by Horner; coefficients are the floats nearest 1/n.
  UMBRA_PRECISE float s = -0.055555556f;
  s = s * u + 0.0588235296f;
  s = s * u - 0.0625f;
  s = s * u + 0.0666666701f;
  s = s * u - 0.0714285746f;
  s = s * u + 0.0769230798f;
  s = s * u - 0.0833333358f;
  s = s * u + 0.0909090936f;
  s = s * u - 0.100000001f;
  s = s * u + 0.111111112f;
  s = s * u - 0.125f;
  s = s * u + 0.142857149f;
  s = s * u - 0.166666672f;
  s = s * u + 0.200000003f;
  s = s * u - 0.25f;
  s = s * u + 0.333333343f;
  s = s * u - 0.5f;
  s = s * u + 1.0f;
  UMBRA_PRECISE float ln = s * u;
  UMBRA_PRECISE float result = ln * kUmbraLog2e + float(e);  // precise: never one fused op
  return result;
}

// log(1 + e^l) = -log(1 - q) for a voxel of log-odds l.
UMBRA_INLINE float umbra_softplus(float l) {
  if (l > 30.0f) return l;
  UMBRA_PRECISE float t = 1.0f + umbra_exp2(l * kUmbraLog2e);
  UMBRA_PRECISE float r = umbra_log2(t) * kUmbraLn2;
  return r;
}

// The noisy-OR delta of one voxel, in fixed point: `others` is S - s_k (the other voxels'
// softplus sum), `ratio_minus_one` is r - 1 and `weight` the ray's weight (1/P of a receiver
// sampled P times).
UMBRA_INLINE UMBRA_I32 umbra_noisy_or_delta(float others, float ratio_minus_one, float weight) {
  UMBRA_PRECISE float f = umbra_exp2(-others * kUmbraLog2e);  // F_-k
  UMBRA_PRECISE float t = 1.0f + ratio_minus_one * f;         // > 0: r > 0 and F <= 1
  UMBRA_PRECISE float d = -(umbra_log2(umbra_maxf(t, 1e-30f)) * kUmbraLn2) * weight;
  d = umbra_minf(umbra_maxf(d, -kVoxelMaxDelta), kVoxelMaxDelta);
  return UMBRA_I32(umbra_round_even(d * kVoxelFixedOne));
}

// s = softplus(l) of one voxel in fixed point.
UMBRA_INLINE UMBRA_U32 umbra_softplus_fixed(float l) {
  UMBRA_PRECISE float s = umbra_minf(umbra_softplus(l) * kVoxelSumOne, 268435456.0f);
  return UMBRA_U32(umbra_round_even(s));
}

// sum + s, saturating at kVoxelRaySumCap (sum <= the cap and s <= 2^28: never wraps).
UMBRA_INLINE UMBRA_U32 umbra_ray_sum_add(UMBRA_U32 sum, UMBRA_U32 s) {
  UMBRA_U32 t = sum + s;
  return t > kVoxelRaySumCap ? kVoxelRaySumCap : t;
}

// The noisy-OR delta of a voxel of fixed-point softplus `own` on a ray of fixed-point sum `sum`.
// A saturated sum leaves others above 112 log-odds, where umbra_exp2 has long reached its
// floor: the exact sum would give the same delta.
UMBRA_INLINE UMBRA_I32 umbra_noisy_or_delta_fixed(UMBRA_U32 sum, UMBRA_U32 own,
                                                  float ratio_minus_one, float weight) {
  UMBRA_U32 others = sum - own;
  // To float in one rounding: both 16-bit halves convert exactly, the scaling is exact.
  UMBRA_PRECISE float high = float(others >> 16) * 65536.0f;
  UMBRA_PRECISE float units = high + float(others & 65535u);
  UMBRA_PRECISE float o = units * (1.0f / kVoxelSumOne);
  return umbra_noisy_or_delta(o, ratio_minus_one, weight);
}

#endif  // UMBRA_KERNELS_VOXEL_COMMON_H

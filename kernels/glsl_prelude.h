#ifndef UMBRA_KERNELS_GLSL_PRELUDE_H
#define UMBRA_KERNELS_GLSL_PRELUDE_H
// What lets one header compile as C++ (the CPU backend, the host side of a Vulkan kernel) and
// as GLSL (glslc -DUMBRA_GLSL): every *_common.h and *_gpu_layout.h includes it first. Keep
// shared code to the subset both languages read alike: functional casts, no references, no
// templates, 4-byte scalars in structs.

#ifdef UMBRA_GLSL
#define UMBRA_INLINE
#define UMBRA_PRECISE precise
#define UMBRA_U32 uint
#define UMBRA_I32 int
// A compile-time constant of both languages.
#define UMBRA_CONSTANT(type, name, value) const type name = value;
#else
#include <math.h>

#include <cstdint>
#define UMBRA_INLINE inline
#define UMBRA_PRECISE
#define UMBRA_U32 std::uint32_t
#define UMBRA_I32 std::int32_t
#define UMBRA_CONSTANT(type, name, value) inline constexpr type name = value;
#endif

#endif  // UMBRA_KERNELS_GLSL_PRELUDE_H

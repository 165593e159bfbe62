#ifndef UMBRA_KERNELS_PYRAMID_WALK_COMMON_H
#define UMBRA_KERNELS_PYRAMID_WALK_COMMON_H
// The tuning of the max-pyramid walk, one definition for the CPU march
// (kernels/cpu/pyramid_walk.hpp) and the shader (kernels/vulkan/shaders/sem_march.comp). It
// changes only the speed, never the values.
#include "kernels/glsl_prelude.h"

#ifndef UMBRA_GLSL
namespace umbra::kernels {
#endif

// Chunks of 2^L consecutive checkpoints, L from kFirstLevel up: a chunk of one target spans at
// most 2^L cells on each axis, so a few level-L blocks cover it.
UMBRA_CONSTANT(int, kFirstLevel, 3)
// Where bounds keep failing (near the target, among buildings) checking costs more than
// marching: after each failure at the finest level the walk marches twice as far before the
// next check, up to kMaxBackoff chunks; a skip resets it.
UMBRA_CONSTANT(int, kMaxBackoff, 8)

#ifndef UMBRA_GLSL
}  // namespace umbra::kernels
#endif

#endif  // UMBRA_KERNELS_PYRAMID_WALK_COMMON_H

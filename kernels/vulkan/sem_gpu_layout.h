#ifndef UMBRA_KERNELS_VULKAN_SEM_GPU_LAYOUT_H
#define UMBRA_KERNELS_VULKAN_SEM_GPU_LAYOUT_H
// The structs the SEM shader and the host exchange, compiled as C++ and as GLSL (glslc
// -DUMBRA_GLSL). Members are 4-byte scalars only, so C++ and the std430 / push-constant rules
// give the same offsets and sizes; tests/test_gpu_layout.cpp pins them.

#include "kernels/glsl_prelude.h"

// One target cell; observer_height is computed on the host exactly as the CPU backend does
// (+infinity for a nodata target, whose mask the host writes as NaN).
struct SemTarget {
  UMBRA_I32 row;
  UMBRA_I32 col;
  float observer_height;
};

// Checkpoint k of an azimuth's ray (index 0, the target itself, is unused).
struct SemCheckpoint {
  UMBRA_I32 d_row;
  UMBRA_I32 d_col;
  float inverse_distance;
};

// Level L (1..levels) of the max pyramid, stored at levels[L - 1] and pyramid[offset...].
struct SemPyramidLevel {
  UMBRA_U32 offset;
  UMBRA_I32 width;
  UMBRA_I32 height;
};

// Push constants of one dispatch.
struct SemParams {
  UMBRA_U32 target_count;
  UMBRA_U32 first_azimuth;  // azimuth of workgroup row y = 0 (long azimuth lists are split)
  UMBRA_U32 ray_stride;     // checkpoints reserved per azimuth
  UMBRA_I32 grid_width;     // heights are stored row by row, grid_width apart
  UMBRA_I32 grid_height;
  UMBRA_I32 pyramid_levels;  // 0: march every checkpoint
  float global_max;          // highest height of the grid (-infinity if all nodata)
};

#ifndef UMBRA_GLSL
// std430 sizes of 4-byte-scalar structs: no padding anywhere.
static_assert(sizeof(SemTarget) == 12 && sizeof(SemCheckpoint) == 12 &&
              sizeof(SemPyramidLevel) == 12 && sizeof(SemParams) == 28);
#endif

// Specialisation constant ids.
#define UMBRA_SEM_SPEC_WORKGROUP 0
#define UMBRA_SEM_SPEC_AZIMUTHS 1
#define UMBRA_SEM_SPEC_EXTRAS 2

#endif

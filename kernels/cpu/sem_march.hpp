#pragma once
// One ray of the SEM march on the CPU: the reference implementation of the kernel.
#include "kernels/max_pyramid.hpp"
#include "kernels/sem_rays.hpp"

namespace umbra::kernels::cpu {

// Largest tan(EL) over checkpoints begin .. end-1 of azimuth `azimuth` from `target`, observer
// at height h0, starting from `best` (-infinity: no mask yet). Nodata (NaN) never wins.
float march_naive(const RayTable& rays, int azimuth, const HeightGrid& grid, CellIndex target,
                  float h0, int begin, int end, float best);

// The same value, bit for bit, skipping chunks of checkpoints whose pyramid bound cannot beat
// the running maximum, and stopping once nothing ahead can.
float march_pyramid(const RayTable& rays, int azimuth, const HeightGrid& grid,
                    const MaxPyramid& pyramid, CellIndex target, float h0, int begin, int end,
                    float best);

// Eight targets side by side in one row march together: their checkpoints are the same
// offsets, so each step loads eight contiguous heights (SIMD). Results equal the scalar
// marches bit for bit. `first` is the leftmost target; all eight must be inside the grid;
// end[j] = rays.first_outside(azimuth, lane j). A lane whose h0 is +infinity never holds the
// group back (use it for nodata targets). best[] starts at -infinity.
inline constexpr int kGroupLanes = 8;
void march_group(const RayTable& rays, int azimuth, const HeightGrid& grid,
                 const MaxPyramid* pyramid, CellIndex first, const float (&h0)[kGroupLanes],
                 const int (&end)[kGroupLanes], float (&best)[kGroupLanes]);

// Index of the checkpoint among 1 .. end-1 with the largest tangent (the first on ties), or 0.
int argmax_checkpoint(const RayTable& rays, int azimuth, const HeightGrid& grid, CellIndex target,
                      float h0, int end);

// Number of nodata checkpoints among 1 .. end-1.
std::uint32_t count_nodata(const RayTable& rays, int azimuth, const HeightGrid& grid,
                           CellIndex target, int end);

}  // namespace umbra::kernels::cpu

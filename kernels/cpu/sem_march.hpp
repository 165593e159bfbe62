#pragma once
// One ray of the SEM march on the CPU: the reference implementation of the kernel.
#include "kernels/max_pyramid.hpp"
#include "kernels/sem_rays.hpp"

namespace umbra::kernels::cpu {

// Largest tan(EL) over checkpoints begin .. end-1 of azimuth `azimuth` from `target`, observer
// at height h0, starting from `best` (-infinity: no mask yet). Nodata (NaN) never wins.
double march_naive(const RayTable& rays, int azimuth, const HeightGrid& grid, CellIndex target,
                   double h0, int begin, int end, double best);

// The same value, bit for bit, skipping chunks of checkpoints whose pyramid bound cannot beat
// the running maximum, and stopping once nothing ahead can.
double march_pyramid(const RayTable& rays, int azimuth, const HeightGrid& grid,
                     const MaxPyramid& pyramid, CellIndex target, double h0, int begin, int end,
                     double best);

// Eight targets side by side in one row march together: their checkpoints are the same
// offsets, so each step loads eight contiguous heights (SIMD). Results equal the scalar
// marches bit for bit. `first` is the leftmost target; all eight must be inside the grid;
// end[j] = rays.first_outside(azimuth, lane j). A lane whose h0 is +infinity never holds the
// group back (use it for nodata targets). best[] starts at -infinity.
inline constexpr int kGroupLanes = 8;
void march_group(const RayTable& rays, int azimuth, const HeightGrid& grid,
                 const MaxPyramid* pyramid, CellIndex first, const double (&h0)[kGroupLanes],
                 const int (&end)[kGroupLanes], double (&best)[kGroupLanes]);

// Number of nodata checkpoints among 1 .. end-1.
std::uint32_t count_nodata(const RayTable& rays, int azimuth, const HeightGrid& grid,
                           CellIndex target, int end);

}  // namespace umbra::kernels::cpu

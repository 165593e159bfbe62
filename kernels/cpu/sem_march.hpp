#pragma once
// One ray of the SEM march on the CPU: the reference implementation of the kernel.
#include "kernels/max_pyramid.hpp"
#include "kernels/sem_rays.hpp"

namespace umbra::kernels::cpu {

// Largest tan(EL) over checkpoints 1 .. end-1 of azimuth `azimuth` from `target`, observer at
// height h0; -infinity when there is none. Nodata (NaN) never wins.
double march_naive(const RayTable& rays, int azimuth, const HeightGrid& grid, CellIndex target,
                   double h0, int end);

// The same value, bit for bit, skipping pyramid blocks whose bound cannot beat the running max.
double march_pyramid(const RayTable& rays, int azimuth, const HeightGrid& grid,
                     const MaxPyramid& pyramid, CellIndex target, double h0, int end);

// Number of nodata checkpoints among 1 .. end-1.
std::uint32_t count_nodata(const RayTable& rays, int azimuth, const HeightGrid& grid,
                           CellIndex target, int end);

}  // namespace umbra::kernels::cpu

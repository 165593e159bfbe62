#pragma once
// Checks every backend makes before it runs the SEM kernel.
#include <span>

#include "kernels/backend.hpp"

namespace umbra::kernels {

// Throws umbra::Error when the output buffers do not hold targets x azimuths values or a target
// lies outside the grid (both are caller bugs, reported as internal errors).
void check_sem_request(const HeightGrid& grid, const SemSettings& settings,
                       std::span<const CellIndex> targets, const SemOutput& output);

}  // namespace umbra::kernels

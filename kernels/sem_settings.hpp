#pragma once
// Inputs and settings of the SEM kernel, shared by every backend.
#include <cmath>
#include <cstdint>
#include <limits>
#include <string_view>

#include "core/grid_view.hpp"

namespace umbra::kernels {

enum class SemMethod {
  naive,    // march every checkpoint to the edge or the max distance (the paper's algorithm)
  pyramid,  // same checkpoints, skipping blocks a max-height pyramid proves cannot raise the mask
  sweep,    // convex-hull sweep along parallel lines (Dozier 1981): amortised O(1) per cell and
            // azimuth, its own (slightly different) sampling; to the DSM edge only
};

SemMethod parse_sem_method(std::string_view name);
std::string_view to_string(SemMethod method);

// 36 000 azimuths: finer steps are below any DSM's angular resolution and only grow the cube.
inline constexpr double kMinAzimuthStepDeg = 0.01;

struct SemSettings {
  double azimuth_step_deg = 1.0;  // must divide 360
  double max_distance_m = std::numeric_limits<double>::infinity();
  double observer_height_m = 0.0;  // added to the DSM height of the target cell
  SemMethod method = SemMethod::pyramid;
  // With `pyramid`, grids whose longest ray is shorter than this many checkpoints are marched
  // in full: bounding chunks pays only on long rays (docs/sem.md). Same values either way; the
  // tests set 0 to force the pyramid everywhere.
  int pyramid_min_ray = 512;
  // With `sweep`, the masks of this many rows of targets are swept and held at once (0: the
  // whole grid): bulk SEM sets it from --memory. Same values at any strip height.
  std::int64_t sweep_strip_rows = 0;

  int azimuth_count() const;
  double azimuth_deg(int index) const { return index * azimuth_step_deg; }
  // The mask azimuth nearest to a grid azimuth in degrees (any value; wraps).
  int nearest_azimuth(double grid_az_deg) const;
  // Throws umbra::Error naming the flag when a value is absurd.
  void validate() const;
};

// Index of the mask azimuth nearest to `grid_az_deg` (any value, wrapped) among `count`
// azimuths `step_deg` apart: the one lookup every consumer of a mask uses.
inline int nearest_azimuth_index(double grid_az_deg, double step_deg, int count) {
  const int a = static_cast<int>(std::lround(grid_az_deg / step_deg)) % count;
  return a < 0 ? a + count : a;
}

// Heights in metres, NaN where the DSM has nodata (nodata never blocks).
struct HeightGrid {
  GridView<const float> heights;
  double cell_width_m = 1.0;
  double cell_height_m = 1.0;
};

}  // namespace umbra::kernels

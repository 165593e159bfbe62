#pragma once
// The horizon sweep of Dozier et al. (1981) and Timonen & Westerholm (2010), `--method sweep`.
//
// For one azimuth every cell is put on one of a family of parallel grid lines: with columns as
// the major axis, cell (r, c) lies on line b = r - round(c * sign * slope), one cell per column,
// the same rounding as the march's checkpoints. Each line is walked once from its far end (in
// the azimuth's direction) back to its near end while the upper convex hull of the cells
// already passed, as (distance along the azimuth, height), is kept on a stack. The tangent from
// a cell to that hull is its horizon, so every cell costs amortised O(1) whatever the ray
// length. Distances are measured along the azimuth (the projection of the cell-centre offset),
// not between cell centres as in the march: the sampling differs slightly from the march's,
// which is why it is tested against a brute-force march of its own sampling, not the march.
#include <cstdint>
#include <vector>

#include "kernels/sem_settings.hpp"

namespace umbra::kernels::cpu {

// tan(mask) at `azimuth_deg` of every cell in rows [row_begin, row_end) into
// tangent_out[(row - row_begin) * width + col] (-infinity when nothing lies ahead, NaN on nodata
// cells), observer at DSM + observer_height_m (>= 0), to the DSM edge. Every cell of those rows
// is written exactly once, with the value the whole-grid sweep gives it: each line is still
// walked from the DSM edge, but lines that miss the rows are skipped and a walk stops once it
// has passed them, so a strip of S rows costs about S + (its distance from the far edge) cells
// per line instead of the whole grid's.
void sweep_azimuth(const HeightGrid& grid, double azimuth_deg, double observer_height_m,
                   std::int64_t row_begin, std::int64_t row_end, float* tangent_out);
// The whole grid.
inline void sweep_azimuth(const HeightGrid& grid, double azimuth_deg, double observer_height_m,
                          float* tangent_out) {
  sweep_azimuth(grid, azimuth_deg, observer_height_m, 0, grid.heights.height, tangent_out);
}

// The cells of the sweep line through `target` that lie ahead of it, as (row, col), nearest
// first: the sampling sweep_azimuth() uses, for brute-force references.
std::vector<CellIndex> sweep_line_ahead(const HeightGrid& grid, double azimuth_deg,
                                        CellIndex target);

// Distance (m) along the azimuth from cell `from` to cell `to` (projection of the offset).
double along_azimuth_m(const HeightGrid& grid, double azimuth_deg, CellIndex from, CellIndex to);

}  // namespace umbra::kernels::cpu

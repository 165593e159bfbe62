#include "kernels/sem_request.hpp"

#include "core/error.hpp"

namespace umbra::kernels {

void check_sem_request(const HeightGrid& grid, const SemSettings& settings,
                       std::span<const CellIndex> targets, const SemOutput& output) {
  const std::size_t expected = targets.size() * static_cast<std::size_t>(settings.azimuth_count());
  if (output.elevation_deg.size() != expected ||
      (!output.edge_reached.empty() && output.edge_reached.size() != expected) ||
      (!output.nodata_cells.empty() && output.nodata_cells.size() != expected) ||
      (!output.horizon_distance_m.empty() && output.horizon_distance_m.size() != expected))
    fail("internal: SEM output buffers hold {} values, {} needed", output.elevation_deg.size(),
         expected);
  for (const CellIndex& t : targets)
    if (!grid.heights.contains(t.row, t.col))
      fail("internal: SEM target ({}, {}) lies outside the {}x{} grid", t.row, t.col,
           grid.heights.width, grid.heights.height);
}

}  // namespace umbra::kernels

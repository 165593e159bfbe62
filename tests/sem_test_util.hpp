#pragma once
// Runs the SEM kernel on a raster for a list of targets.
#include <vector>

#include "kernels/backend.hpp"
#include "raster/raster.hpp"

namespace umbra::test {

struct SemRun {
  std::vector<float> elevation_deg;  // target-major
  std::vector<std::uint8_t> edge_reached;
  std::vector<std::uint32_t> nodata_cells;
};

inline SemRun run_sem(const raster::Raster<float>& dsm, const std::vector<CellIndex>& targets,
                      const kernels::SemSettings& settings, kernels::Backend& backend,
                      bool count_nodata = true) {
  const std::size_t n = targets.size() * static_cast<std::size_t>(settings.azimuth_count());
  SemRun run{std::vector<float>(n), std::vector<std::uint8_t>(n),
             std::vector<std::uint32_t>(count_nodata ? n : 0)};
  backend.get<kernels::SemKernel>().run(
      {dsm.view(), dsm.georef.transform.cell_width_m, dsm.georef.transform.cell_height_m}, targets,
      settings, {run.elevation_deg, run.edge_reached, run.nodata_cells, {}});
  return run;
}

inline std::vector<CellIndex> all_cells(std::int64_t width, std::int64_t height) {
  std::vector<CellIndex> cells;
  for (std::int64_t r = 0; r < height; ++r)
    for (std::int64_t c = 0; c < width; ++c) cells.push_back({r, c});
  return cells;
}

}  // namespace umbra::test

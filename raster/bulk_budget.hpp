#pragma once
// What a bulk SEM run will need, worked out from its plan before anything is read or written:
// a DSM of 10^6 x 10^6 cells is refused in a second with the numbers and the flag that helps,
// not after a minute of allocation ending in bad_alloc.
#include <cstdint>

#include "kernels/sem_settings.hpp"
#include "raster/raster.hpp"
#include "raster/sem_bulk.hpp"

namespace umbra::raster {

struct BulkBudget {
  // DSM window, its max pyramid, tile buffers in flight, GDAL's cache, the program's own code
  double working_bytes = 0;
  double output_bytes = 0;  // every output, uncompressed
  std::int64_t window_cells = 0;
};

BulkBudget estimate_bulk_budget(const Georef& g, const kernels::SemSettings& settings,
                                const BulkOutputs& outputs, std::int64_t halo_cells);

// --method sweep: the rows asked (0: the whole grid, or the region's rows for a plan's tile)
// when their masks fit the budget, else the
// most rows (whole bulk tiles, at least one) that do; other methods unchanged.
kernels::SemSettings fit_sweep_to_budget(const Georef& g, kernels::SemSettings settings,
                                         const BulkOutputs& outputs, std::int64_t halo_cells);

// Throws umbra::Error when the working memory exceeds `memory_budget` bytes (0: 3/4 of the
// physical memory) or the outputs cannot fit the free space of their folders even at 4:1
// compression; warns when they fit only compressed.
void check_bulk_budget(const Georef& g, const kernels::SemSettings& settings,
                       const BulkOutputs& outputs, std::int64_t halo_cells);

// "1.5 GiB", "3.2 TiB".
std::string format_bytes(double bytes);

// The physical memory of this machine in bytes.
std::uint64_t physical_memory_bytes();

}  // namespace umbra::raster

#pragma once
// `umbra sem --plan`: writing a tile plan of a bulk run, and computing one of its tiles
// (docs/scale.md). The bulk run itself is raster::run_bulk_sem over the tile's region.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kernels/backend.hpp"
#include "kernels/sem_settings.hpp"
#include "raster/visible_satellites.hpp"

namespace umbra::cli {

struct PlanRequest {
  std::string dsm, plan, mask;  // mask empty: every cell (--all)
  std::int64_t tiles = 0, tile_size = 0, bulk_tile = 128;
  kernels::SemSettings settings;
  bool float_cube = false;
  std::vector<std::string> derived;  // svf, vsf, mean_mask, open_sky
  double cutoff_deg = 15;
  std::string compress = "deflate";
  // --visible-count: the satellites' directions at every epoch, stored in the plan so that every
  // tile counts against the same sky without the orbit files.
  std::optional<raster::SkyEpochs> sky;
};
void write_plan(const PlanRequest& request);

struct TileRequest {
  std::string plan, dir, memory;  // dir empty: the plan's default folder
  std::int64_t tile = 0;
};
void run_plan_tile(const TileRequest& request, kernels::Backend& backend);

}  // namespace umbra::cli

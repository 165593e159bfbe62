#include "cli/sem_plans.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "raster/bulk_budget.hpp"
#include "raster/sem_bulk.hpp"
#include "raster/sem_plan.hpp"

namespace umbra::cli {
namespace {

nlohmann::json bulk_json(const PlanRequest& r) {
  const kernels::SemSettings& s = r.settings;
  return {{"mask", r.mask.empty() ? "" : std::filesystem::absolute(r.mask).string()},
          {"float", r.float_cube},
          {"cutoff_deg", r.cutoff_deg},
          {"compress", r.compress},
          {"bulk_tile_cells", r.bulk_tile},
          {"azimuth_step_deg", s.azimuth_step_deg},
          {"max_distance_m",
           std::isfinite(s.max_distance_m) ? nlohmann::json(s.max_distance_m) : nlohmann::json()},
          {"observer_height_m", s.observer_height_m},
          {"method", std::string(kernels::to_string(s.method))},
          {"pyramid_min_ray", s.pyramid_min_ray}};
}

nlohmann::json sky_json(const raster::SkyEpochs& sky) {
  return {{"cutoff_deg", sky.cutoff_deg}, {"epochs", sky.directions}};
}

raster::SkyEpochs sky_of(const nlohmann::json& j) {
  raster::SkyEpochs sky;
  sky.cutoff_deg = j.at("cutoff_deg").get<double>();
  sky.directions = j.at("epochs").get<std::vector<std::vector<std::array<double, 2>>>>();
  if (sky.directions.empty()) fail("--visible-count: no epoch in the plan");
  return sky;
}

kernels::SemSettings settings_of(const nlohmann::json& b) {
  kernels::SemSettings s;
  s.azimuth_step_deg = b.at("azimuth_step_deg").get<double>();
  s.max_distance_m = b.at("max_distance_m").is_null() ? std::numeric_limits<double>::infinity()
                                                      : b.at("max_distance_m").get<double>();
  s.observer_height_m = b.at("observer_height_m").get<double>();
  s.method = kernels::parse_sem_method(b.at("method").get<std::string>());
  s.pyramid_min_ray = b.at("pyramid_min_ray").get<int>();
  s.validate();
  return s;
}

// Tile k's outputs: the plan's encoding and its products, each at its path in `dir`.
raster::BulkOutputs outputs_of(const raster::SemPlan& plan, const std::filesystem::path& dir,
                               std::size_t k) {
  const nlohmann::json& b = plan.bulk;
  raster::BulkOutputs outputs;
  outputs.float_cube = b.at("float").get<bool>();
  outputs.open_sky_cutoff_deg = b.at("cutoff_deg").get<double>();
  outputs.compression = raster::parse_compression(b.at("compress").get<std::string>());
  outputs.tile_size = b.at("bulk_tile_cells").get<std::int64_t>();
  for (const auto& product : plan.products) {
    const auto path = raster::tile_product_path(dir, k, product);
    if (product == "cube")
      outputs.cube = path;
    else if (product == "svf")
      outputs.svf = path;
    else if (product == "vsf")
      outputs.vsf = path;
    else if (product == "mean_mask")
      outputs.mean_mask = path;
    else if (product == "open_sky")
      outputs.open_sky = path;
    else if (product == "visible") {
      outputs.visible = path;
      outputs.sky = sky_of(b.at("visible_sky"));
    } else
      fail("unknown product '{}'", product);
  }
  return outputs;
}

}  // namespace

void write_plan(const PlanRequest& r) {
  if ((r.tiles > 0) == (r.tile_size > 0))
    fail("--plan: give the tiles as --tiles N or --tile-size CELLS (one of them)");
  const auto dsm = raster::RasterSource::open(r.dsm, raster::GridCheck::metric_north_up);
  const raster::Georef& g = dsm.georef();
  const kernels::SemSettings settings = raster::clamp_max_distance(r.settings, g);
  raster::SemPlan plan;
  plan.dsm = std::filesystem::absolute(r.dsm);
  plan.dsm_width = g.width, plan.dsm_height = g.height;
  plan.plan_tile = r.tiles > 0
                       ? raster::plan_tile_for_count(g.width, g.height, r.tiles, r.bulk_tile)
                       : (r.tile_size + r.bulk_tile - 1) / r.bulk_tile * r.bulk_tile;
  plan.tiles = raster::plan_tiles(g.width, g.height, plan.plan_tile, r.bulk_tile);
  log::info("--plan: checksums of the DSM's values in {} tiles", plan.tiles.size());
  raster::DsmChecksums checksums = raster::dsm_checksums(dsm, plan.tiles);
  if (checksums.valid_cells == 0)
    fail("{}: band 1 has no valid cell (every cell is nodata)", r.dsm);
  plan.dsm_checksum = checksums.whole;
  plan.dsm_tile_checksums = std::move(checksums.tiles);
  const std::int64_t whole = std::max(g.width, g.height);
  plan.halo_cells = raster::halo_cells(g.transform, settings.max_distance_m, whole);
  plan.whole_dsm_halo = plan.halo_cells >= whole;
  PlanRequest stored = r;
  stored.settings = settings;
  plan.bulk = bulk_json(stored);
  if (r.sky) plan.bulk["visible_sky"] = sky_json(*r.sky);
  plan.products = {"cube"};
  for (const auto& d : r.derived) plan.products.push_back(d);
  if (r.sky) plan.products.push_back("visible");
  const raster::BulkOutputs outputs = outputs_of(plan, ".", 0);  // every tile's products
  kernels::SemSettings per_tile = settings;  // the sweep holds the masks of a tile's rows
  if (settings.method == kernels::SemMethod::sweep)
    per_tile.sweep_strip_rows = std::min(plan.plan_tile, g.height);
  plan.memory_estimate_bytes =
      raster::estimate_bulk_budget(g, per_tile, outputs, plan.halo_cells).working_bytes;
  if (plan.whole_dsm_halo)
    log::warn(
        "--plan: rays run to the DSM edge (no --max-distance), so every tile reads the whole "
        "DSM ({}x{} cells) as its halo: each process holds all of it; give --max-distance to "
        "bound the halo",
        g.width, g.height);
  raster::write_sem_plan(r.plan, plan);
  log::info("wrote {}: {} tiles of {} cells ({}x{} DSM), halo {} cells, about {} per tile", r.plan,
            plan.tiles.size(), plan.plan_tile, g.width, g.height, plan.halo_cells,
            raster::format_bytes(plan.memory_estimate_bytes));
}

void run_plan_tile(const TileRequest& r, kernels::Backend& backend) {
  const raster::SemPlan plan = raster::read_sem_plan(r.plan);
  if (r.tile < 0 || r.tile >= static_cast<std::int64_t>(plan.tiles.size()))
    fail("--tile {}: the plan {} has tiles 0 .. {}", r.tile, r.plan, plan.tiles.size() - 1);
  const auto k = static_cast<std::size_t>(r.tile);
  const std::filesystem::path dir =
      r.dir.empty() ? raster::default_tiles_dir(r.plan) : std::filesystem::path(r.dir);
  std::filesystem::create_directories(dir);
  if (raster::tile_complete(plan, dir, k)) {
    log::info("tile {} of {}: already complete in {}", k, plan.tiles.size(), dir.string());
    return;
  }
  const auto dsm = raster::RasterSource::open(plan.dsm, raster::GridCheck::metric_north_up);
  raster::verify_dsm_for_tile(plan, r.plan, dsm, k);
  kernels::SemSettings settings;
  raster::BulkOutputs outputs;
  std::string mask;
  try {
    settings = settings_of(plan.bulk);
    outputs = outputs_of(plan, dir, k);
    mask = plan.bulk.at("mask").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    fail("{}: damaged plan settings ({})", r.plan, e.what());
  } catch (const Error& e) {
    fail("{}: damaged plan settings ({})", r.plan, e.what());
  }
  if (!r.memory.empty()) outputs.memory_budget = parse_memory_size(r.memory, "--memory");
  outputs.region = plan.tiles[k];
  const raster::TargetMask targets =
      mask.empty() ? raster::TargetMask::all() : raster::TargetMask::open(mask, dsm.georef());
  const raster::GridRegion& t = plan.tiles[k];
  log::info("tile {} of {}: rows {}..{}, columns {}..{} of {}", k, plan.tiles.size(), t.row,
            t.row + t.height - 1, t.col, t.col + t.width - 1, plan.dsm.string());
  const raster::BulkSummary s = raster::run_bulk_sem(dsm, targets, settings, outputs, backend);
  raster::mark_tile_complete(plan, dir, k);
  log::info(
      "tile {}: {} target cells; time: kernel {:.2f} s, quantisation and derived rasters {:.2f} "
      "s, waiting for GeoTIFF writes {:.2f} s; wrote {}",
      k, s.targets, s.kernel_seconds, s.products_seconds, s.write_seconds,
      raster::tile_product_path(dir, k, "cube").string());
}

}  // namespace umbra::cli

// umbra mosaic PLAN -o CUBE.vrt|CUBE.tif: the tiles of a bulk SEM plan as one raster per product.
#include <numeric>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "raster/gdal_io.hpp"
#include "raster/sem_plan.hpp"

namespace umbra::cli {
namespace {

struct MosaicOptions {
  std::string plan, output, tiles_dir, compress = "deflate";
};

// cube.vrt -> cube.svf.vrt for a derived product.
std::filesystem::path product_output(const std::filesystem::path& cube,
                                     const std::string& product) {
  if (product == "cube") return cube;
  return cube.parent_path() / (cube.stem().string() + "." + product + cube.extension().string());
}

void run_mosaic(const MosaicOptions& o) {
  const std::filesystem::path out(o.output);
  const std::string ext = out.extension().string();
  if (ext != ".vrt" && ext != ".tif" && ext != ".tiff")
    fail("-o {}: a mosaic is a .vrt (references the tiles) or a .tif (one COG)", o.output);
  const raster::SemPlan plan = raster::read_sem_plan(o.plan);
  const std::filesystem::path dir =
      o.tiles_dir.empty() ? raster::default_tiles_dir(o.plan) : std::filesystem::path(o.tiles_dir);
  // A complete tile is skipped by a rerun whatever the DSM now holds: the mosaic checks the
  // whole DSM against the plan once, so tiles of an old and a new DSM are never joined.
  std::vector<std::size_t> every(plan.tiles.size());
  std::iota(every.begin(), every.end(), std::size_t{0});
  raster::verify_dsm_tiles(plan, o.plan,
                           raster::RasterSource::open(plan.dsm, raster::GridCheck::metric_north_up),
                           every);
  for (const auto& product : plan.products) {
    const auto path = product_output(out, product);
    raster::mosaic_product(plan, dir, product, path, raster::parse_compression(o.compress));
    log::info("wrote {} ({} tiles)", path.string(), plan.tiles.size());
  }
}

}  // namespace

void add_mosaic_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<MosaicOptions>();
  CLI::App* cmd = app.add_subcommand(
      "mosaic",
      "The tiles of a bulk SEM plan (umbra sem --plan) as one raster per product: a VRT that\n"
      "references them, or one COG. Every tile must be complete; a missing one is named.\n"
      "  umbra mosaic plan.json -o cube.vrt          (cube.svf.vrt ... for derived rasters)\n"
      "  umbra mosaic plan.json -o cube.tif --tiles-dir /scratch/tiles");
  cmd->add_option("plan", o->plan, "The plan JSON")->required();
  cmd->add_option("-o,--output", o->output, "Mosaic of the cube: .vrt or .tif (COG)")->required();
  cmd->add_option("--tiles-dir", o->tiles_dir,
                  "Folder of the tiles (default: PLAN_STEM.tiles beside the plan)");
  cmd->add_option("--compress", o->compress, "COG compression: deflate or zstd")
      ->check(CLI::IsMember({"deflate", "zstd"}))
      ->capture_default_str();
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_mosaic(*o);
  });
}

}  // namespace umbra::cli

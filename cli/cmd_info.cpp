// umbra info: what a raster or SEM cube holds.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "raster/gdal_io.hpp"
#include "raster/sem_cube.hpp"
#include "raster/sem_products.hpp"

namespace umbra::cli {
namespace {

void run_info(const std::string& path, bool json) {
  const auto source = raster::RasterSource::open(path, raster::GridCheck::any);
  const auto& g = source.georef();
  const auto cube = raster::read_cube_info(source);
  nlohmann::json doc;
  doc["file"] = path;
  doc["width"] = g.width;
  doc["height"] = g.height;
  doc["bands"] = source.band_count();
  doc["data_type"] = source.data_type_name();
  doc["crs"] = raster::crs_name(g.crs_wkt);
  // The key keeps its name (scripts read it); the unit says what the numbers are in.
  const std::string unit = raster::crs_linear_unit(g.crs_wkt);
  doc["cell_size_m"] = {g.transform.cell_width_m, g.transform.cell_height_m};
  doc["cell_size_unit"] = unit;
  doc["extent"] = {g.transform.origin_x,
                   g.transform.origin_y - g.height * g.transform.cell_height_m,
                   g.transform.origin_x + g.width * g.transform.cell_width_m, g.transform.origin_y};
  const auto nodata = source.nodata();
  doc["nodata"] = nodata ? nlohmann::json(*nodata) : nlohmann::json(nullptr);
  if (cube) {
    doc["sem_cube"] = {{"azimuth_step_deg", cube->settings.azimuth_step_deg},
                       {"azimuths", cube->settings.azimuth_count()},
                       {"quantisation",
                        cube->is_float ? "float32 degrees" : "uint8, 0.5 deg per step, rounded up"},
                       {"max_distance_m", std::isfinite(cube->settings.max_distance_m)
                                              ? nlohmann::json(cube->settings.max_distance_m)
                                              : nlohmann::json("to the DSM edge")},
                       {"observer_height_m", cube->settings.observer_height_m},
                       {"method", std::string(kernels::to_string(cube->settings.method))}};
    // Range over all bands, in degrees.
    if (const auto range = source.min_max_all_bands()) {
      const double scale = cube->is_float ? 1.0 : raster::kCubeStepDeg;
      doc["value_range"] = {range->first * scale, range->second * scale};
      doc["value_unit"] = "degrees";
    } else {
      doc["value_range"] = nullptr;
    }
  } else {
    try {
      auto [lo, hi] = source.min_max(1);
      doc["value_range"] = {lo, hi};
    } catch (const std::exception&) {
      doc["value_range"] = nullptr;
    }
  }
  if (json) {
    std::cout << doc.dump(1) << "\n";
    return;
  }
  std::cout << fmt::format("file:       {}\n", path);
  std::cout << fmt::format("size:       {} x {} cells, {} band(s), {}\n", g.width, g.height,
                           source.band_count(), source.data_type_name());
  std::cout << fmt::format("crs:        {}\n", doc["crs"].get<std::string>());
  std::cout << fmt::format("cell size:  {:g} x {:g} {}\n", g.transform.cell_width_m,
                           g.transform.cell_height_m, unit);
  std::cout << fmt::format("extent:     {:.3f} {:.3f} {:.3f} {:.3f} (xmin ymin xmax ymax)\n",
                           doc["extent"][0].get<double>(), doc["extent"][1].get<double>(),
                           doc["extent"][2].get<double>(), doc["extent"][3].get<double>());
  std::cout << fmt::format("nodata:     {}\n", nodata ? fmt::format("{:g}", *nodata) : "none");
  if (!doc["value_range"].is_null())
    std::cout << fmt::format("range:      {:g} .. {:g}{}\n", doc["value_range"][0].get<double>(),
                             doc["value_range"][1].get<double>(), cube ? " deg" : "");
  else
    std::cout << "range:      no valid cell\n";
  if (cube)
    std::cout << fmt::format(
        "SEM cube:   {} azimuths every {:g} deg, {}, max distance {}, observer height {:g} m, "
        "method {}\n",
        cube->settings.azimuth_count(), cube->settings.azimuth_step_deg,
        doc["sem_cube"]["quantisation"].get<std::string>(),
        doc["sem_cube"]["max_distance_m"].dump(), cube->settings.observer_height_m,
        doc["sem_cube"]["method"].get<std::string>());
}

}  // namespace

void add_info_command(CLI::App& app, const GlobalOptions& global) {
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Size, CRS, cell size, nodata and value range of a raster; for a SEM cube also its "
      "azimuth step and quantisation.\n  umbra info CUBE.tif [--json]");
  cmd->add_option("file", *path, "Raster or SEM cube")->required();
  cmd->add_flag("--json", *json, "Machine-readable output");
  cmd->callback([path, json, &global] {
    apply_global_options(global);
    run_info(*path, *json);
  });
}

}  // namespace umbra::cli

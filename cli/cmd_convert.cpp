// umbra convert: raster conversions (GeoTIFF/COG, colour PNG, one cube azimuth, cube to CSV).
#include <iostream>
#include <optional>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "raster/png_render.hpp"
#include "raster/sem_cube.hpp"

namespace umbra::cli {
namespace {

struct ConvertOptions {
  std::string input, output;
  bool cog = false;
  std::string compress = "deflate";
  std::string colormap = "viridis";
  std::optional<double> min, max;
  std::string label;
  std::optional<double> azimuth;
  std::vector<std::string> points;
  std::string points_file;
};

std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

void run_convert(const ConvertOptions& o) {
  const NamedPath inputs[] = {{"INPUT", o.input}, {"--points", o.points_file}};
  const NamedPath outputs[] = {{"OUTPUT", o.output}};
  check_outputs_distinct(inputs, outputs);
  const std::string ext = o.output == "-" ? ".csv" : extension_of(o.output);
  const auto source = raster::RasterSource::open(o.input, raster::GridCheck::any);
  const auto cube = raster::read_cube_info(source);
  const bool to_points = !o.points.empty() || !o.points_file.empty();

  if (to_points) {
    if (!cube)
      fail("{}: not an umbra SEM cube; --point/--points read masks out of a cube", o.input);
    std::vector<raster::WorldPoint> points;
    for (std::size_t i = 0; i < o.points.size(); ++i) {
      auto p = raster::parse_point(o.points[i]);
      p.id = std::to_string(i);
      points.push_back(p);
    }
    if (!o.points_file.empty())
      for (auto& p : raster::read_points_csv(o.points_file)) points.push_back(std::move(p));
    const auto masks = raster::cube_masks_at(source, *cube, points);
    std::ostringstream text;
    raster::write_masks_csv(text, masks, cube->settings);
    write_text_file(o.output, [&](std::ostream& out) { out << text.str(); });
    if (o.output != "-") log::info("wrote {} ({} points)", o.output, masks.size());
    return;
  }

  std::optional<raster::Raster<float>> band;
  if (o.azimuth) {
    if (!cube) fail("{}: not an umbra SEM cube; --azimuth picks a band of a cube", o.input);
    band = raster::cube_band_deg(source, *cube, *o.azimuth);
  }
  if (ext == ".png") {
    raster::ColourScale scale{o.colormap, o.min, o.max, o.label};
    if (!band) {
      if (source.band_count() != 1 && !cube)
        log::warn("{}: {} bands; rendering band 1", o.input, source.band_count());
      band = cube ? raster::cube_band_deg(source, *cube, 0.0) : source.read_all(1);
      if (cube && scale.label.empty()) scale.label = "mask at azimuth 0 deg";
    } else if (scale.label.empty()) {
      scale.label = fmt::format("mask at azimuth {:g} deg", *o.azimuth);
    }
    raster::write_colour_png(o.output, *band, scale);
  } else if (ext == ".tif" || ext == ".tiff") {
    const auto compression = raster::parse_compression(o.compress);
    if (band) {
      if (o.cog) log::warn("--cog applies to whole-raster copies; writing a tiled GeoTIFF");
      raster::write_geotiff(o.output, *band, compression);
    } else {
      raster::translate_to_geotiff(o.input, o.output, o.cog, compression);
    }
  } else {
    fail("{}: unknown output type '{}' (expected .tif, .png, or .csv with --point/--points)",
         o.output, ext);
  }
  log::info("wrote {}", o.output);
}

}  // namespace

void add_convert_command(CLI::App& app, const GlobalOptions& global) {
  auto options = std::make_shared<ConvertOptions>();
  ConvertOptions& o = *options;
  CLI::App* cmd = app.add_subcommand(
      "convert",
      "Raster conversions, chosen by the output's extension and flags:\n"
      "  umbra convert IN.asc OUT.tif [--cog]          any GDAL raster to tiled GeoTIFF / COG\n"
      "  umbra convert SVF.tif OUT.png --colormap magma colour PNG with a legend\n"
      "  umbra convert CUBE.tif AZ90.tif --azimuth 90  one azimuth of a SEM cube, in degrees\n"
      "  umbra convert CUBE.tif MASKS.csv --points P.csv  cube to per-point CSV");
  cmd->add_option("input", o.input, "Input raster or SEM cube")->required();
  cmd->add_option("output", o.output, "Output: .tif, .png, or .csv (- for stdout)")->required();
  cmd->add_flag("--cog", o.cog, "Write a Cloud Optimized GeoTIFF");
  cmd->add_option("--compress", o.compress, "deflate or zstd")
      ->check(CLI::IsMember({"deflate", "zstd"}))
      ->capture_default_str();
  cmd->add_option("--colormap", o.colormap,
                  "PNG colour map: viridis, magma, inferno, plasma, turbo, gray")
      ->capture_default_str();
  cmd->add_option("--min", o.min, "PNG: value at the bottom of the colour scale")
      ->check(finite_in(-1e30, 1e30));
  cmd->add_option("--max", o.max, "PNG: value at the top of the colour scale")
      ->check(finite_in(-1e30, 1e30));
  cmd->add_option("--label", o.label, "PNG: legend title");
  cmd->add_option("--azimuth", o.azimuth, "Cube: the azimuth band to extract (degrees)")
      ->check(finite_in(0, 360, "deg"));
  auto* point = cmd->add_option("--point", o.points, "Cube to CSV: a point X,Y (repeatable)");
  auto* points = cmd->add_option("--points", o.points_file, "Cube to CSV: CSV of points (x,y)");
  cmd->get_option("--azimuth")->excludes(point)->excludes(points);
  cmd->callback([options, &global] {
    apply_global_options(global);
    run_convert(*options);
  });
}

}  // namespace umbra::cli

// umbra tiles pack|query|unpack|info: compact terrain and building-boundary tiles for real-time
// 3D-mapping-aided positioning (seed 001, Section 4).
#include <fmt/format.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "positioning/map_tiles.hpp"
#include "raster/building_footprints.hpp"
#include "raster/gdal_io.hpp"
#include "raster/points.hpp"

namespace umbra::cli {
namespace {

struct PackOptions {
  std::string dsm, dtm, footprints, output;
  positioning::TileSettings tiles;
  positioning::DsmCandidateRules rules;
  SemFlags sem;
  bool json = false;
};

void run_pack(const PackOptions& o, const GlobalOptions& global) {
  const NamedPath inputs[] = {{"DSM", o.dsm}, {"--dtm", o.dtm}, {"--footprints", o.footprints}};
  const NamedPath outputs[] = {{"-o", o.output}};
  check_outputs_distinct(inputs, outputs);
  o.tiles.validate(o.rules.spacing_m);
  const kernels::SemSettings sem = o.sem.settings();
  const auto dsm = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
  const auto heights = dsm.read_all();
  const auto dtm = raster::RasterSource::open(o.dtm, raster::GridCheck::metric_north_up).read_all();
  raster::require_frame_crs(o.dtm, dtm.georef.crs_wkt, heights.georef.crs_wkt, "the DSM is");
  positioning::DsmCandidateRules rules = o.rules;
  if (!o.footprints.empty())
    rules.inside_footprint = raster::inside_buildings_mask(o.footprints, heights.georef);
  auto backend = make_backend(global);
  const auto s =
      positioning::pack_tiles(o.output, dsm, heights, dtm, sem, rules, o.tiles, *backend);
  const double km2 = s.area_km2;
  if (o.json) {
    nlohmann::ordered_json j;
    j["tiles"] = s.tiles;
    j["area_km2"] = km2;
    j["positions"] = s.positions;
    j["terrain"] = {{"cells", s.terrain_cells},
                    {"raw_bytes", s.terrain_raw},
                    {"deflate_bytes", s.terrain_deflate},
                    {"zstd_bytes", s.terrain_zstd},
                    {"raw_bytes_per_km2", static_cast<double>(s.terrain_raw) / km2},
                    {"step_m", o.tiles.terrain_step_m},
                    {"max_error_m", s.max_terrain_error_m}};
    j["boundaries"] = {{"raw_bytes", s.boundary_raw},
                       {"deflate_bytes", s.boundary_deflate},
                       {"zstd_bytes", s.boundary_zstd},
                       {"bytes_per_boundary", s.positions ? static_cast<double>(s.boundary_raw) /
                                                                static_cast<double>(s.positions)
                                                          : 0.0}};
    std::cout << j.dump(2) << '\n';
  }
  log::info(
      "tiles: {} tiles ({:.3f} km²), terrain {} B raw ({:.0f} kB/km²; deflate {} B, zstd {} B; "
      "error <= {:.3f} m), {} boundaries {} B raw ({:.0f} B each; deflate {} B, zstd {} B); "
      "wrote {}",
      s.tiles, km2, s.terrain_raw, static_cast<double>(s.terrain_raw) / km2 / 1e3,
      s.terrain_deflate, s.terrain_zstd, s.max_terrain_error_m, s.positions, s.boundary_raw,
      s.positions ? static_cast<double>(s.boundary_raw) / static_cast<double>(s.positions) : 0.0,
      s.boundary_deflate, s.boundary_zstd, o.output);
}

struct QueryOptions {
  std::string tiles, centre, azimuths, output;
  double search = 100;
  bool json = false;
};

void run_query(const QueryOptions& o) {
  const NamedPath inputs[] = {{"TILES", o.tiles}};
  const NamedPath outputs[] = {{"-o", o.output}};
  check_outputs_distinct(inputs, outputs);
  const raster::WorldPoint c = raster::parse_point(o.centre, "--centre");
  positioning::TileQuery q{c.x, c.y, o.search, {}};
  std::string field;
  for (std::size_t k = 0; k <= o.azimuths.size(); ++k) {
    if (k == o.azimuths.size() || o.azimuths[k] == ',') {
      char* end = nullptr;
      const double v = std::strtod(field.c_str(), &end);
      if (field.empty() || *end != '\0' || !std::isfinite(v))
        fail("--azimuths '{}': '{}' is not an azimuth in degrees", o.azimuths, field);
      q.azimuths_deg.push_back(v);
      field.clear();
    } else {
      field += o.azimuths[k];
    }
  }
  const auto a = positioning::query_tiles(o.tiles, q);
  write_text_file(o.output.empty() ? "-" : o.output, [&](std::ostream& out) {
    out << "x,y,ground_m";
    for (int i : a.azimuth_index) out << ",el_" << i;
    out << '\n';
    for (std::size_t p = 0; p < a.x.size(); ++p) {
      out << fmt::format("{:.3f},{:.3f},{:.2f}", a.x[p], a.y[p], a.ground_m[p]);
      for (auto b : a.bytes[p]) out << fmt::format(",{:g}", positioning::boundary_elevation_deg(b));
      out << '\n';
    }
  });
  if (o.json) {
    nlohmann::ordered_json j;
    j["positions"] = a.x.size();
    j["azimuths"] = a.azimuth_index.size();
    j["raw_bytes"] = a.raw_bytes;
    j["deflate_bytes"] = a.deflate_bytes;
    j["zstd_bytes"] = a.zstd_bytes;
    std::cerr << j.dump(2) << '\n';
  }
  log::info("tiles query: {} positions x {} azimuths = {} B ({} B deflate, {} B zstd)", a.x.size(),
            a.azimuth_index.size(), a.raw_bytes, a.deflate_bytes, a.zstd_bytes);
}

}  // namespace

void add_tiles_command(CLI::App& app, const GlobalOptions& global) {
  CLI::App* tiles = app.add_subcommand(
      "tiles",
      "Compact map tiles (seed 001, Section 4): terrain on a 5 m grid as a 4-byte origin plus\n"
      "12-bit relative heights, and the building boundary (SEM, one byte per azimuth) of every\n"
      "outdoor candidate position, per square tile, each part compressed on its own.\n"
      "  umbra tiles pack dsm.tif --dtm dtm.tif -o city.umt --compression zstd\n"
      "  umbra tiles query city.umt --centre 147800,6398700 --azimuths 12.5,97,233 -o area.csv\n"
      "  umbra tiles unpack city.umt --terrain terrain.tif --boundaries boundaries.tif\n"
      "  umbra shadowmatch city.umt sim.csv -o track.csv      (shadow matching from the tiles)");
  tiles->require_subcommand(1);

  auto p = std::make_shared<PackOptions>();
  p->sem.observer_height = 1.5;
  p->sem.max_distance = 500;
  CLI::App* pack = tiles->add_subcommand("pack", "DSM + DTM -> tiles");
  pack->add_option("dsm", p->dsm, "DSM (projected CRS in metres)")->required();
  pack->add_option("--dtm", p->dtm, "Terrain model (heights, building test)")->required();
  pack->add_option("-o,--output", p->output, "Tile file (.umt)")->required();
  pack->add_option("--footprints", p->footprints,
                   "Building footprints whose cells are no candidates (as shadowmatch)");
  pack->add_option("--tile", p->tiles.tile_m, "Tile side, m")
      ->check(finite_in(10, 10000, "m"))
      ->capture_default_str();
  pack->add_option("--terrain-cell", p->tiles.terrain_cell_m, "Terrain grid, m")
      ->check(finite_in(0.1, 1000, "m"))
      ->capture_default_str();
  pack->add_option("--terrain-step", p->tiles.terrain_step_m,
                   "12-bit height step, m (error <= step/2, range 4094 steps per tile)")
      ->check(finite_in(0.001, 10, "m"))
      ->capture_default_str();
  pack->add_option("--grid", p->rules.spacing_m, "Candidate spacing, m (as shadowmatch --grid)")
      ->check(finite_in(0.1, 100, "m"))
      ->capture_default_str();
  pack->add_option("--building-height", p->rules.building_height_m,
                   "DSM - DTM above this is a building cell, m")
      ->check(finite_in(0.1, 100, "m"))
      ->capture_default_str();
  pack->add_option("--compression", p->tiles.compression, "none, deflate or zstd")
      ->capture_default_str();
  pack->add_flag("--json", p->json, "Print the sizes as JSON");
  add_sem_flags(pack, p->sem);
  pack->callback([p, &global] {
    apply_global_options(global);
    run_pack(*p, global);
  });

  auto q = std::make_shared<QueryOptions>();
  CLI::App* query =
      tiles->add_subcommand("query", "The boundaries of a search area at given azimuths");
  query->add_option("tiles", q->tiles, "Tile file")->required();
  query->add_option("--centre", q->centre, "X,Y of the search area's centre")->required();
  query->add_option("--search", q->search, "Side of the search square, m")
      ->check(finite_in(1, 5000, "m"))
      ->capture_default_str();
  query
      ->add_option("--azimuths", q->azimuths,
                   "Satellite azimuths, deg from grid north, comma-separated (each to the "
                   "nearest boundary azimuth)")
      ->required();
  query->add_option("-o,--output", q->output,
                    "CSV x,y,ground_m,el_<azimuth index>... (default stdout)");
  query->add_flag("--json", q->json, "Print the answer's sizes as JSON (stderr)");
  query->callback([q, &global] {
    apply_global_options(global);
    run_query(*q);
  });

  auto u = std::make_shared<std::array<std::string, 3>>();
  CLI::App* unpack = tiles->add_subcommand("unpack", "Tiles -> terrain GeoTIFF and boundary bands");
  unpack->add_option("tiles", (*u)[0], "Tile file")->required();
  unpack->add_option("--terrain", (*u)[1], "Terrain GeoTIFF (float32, the terrain grid)");
  unpack->add_option("--boundaries", (*u)[2],
                     "Boundary GeoTIFF on the candidate lattice: one uint8 band per azimuth in "
                     "0.5 degree steps, 255 not a candidate");
  unpack->callback([u, &global] {
    apply_global_options(global);
    if ((*u)[1].empty() && (*u)[2].empty()) fail("unpack: give --terrain and/or --boundaries");
    if (!(*u)[1].empty()) check_seekable_output((*u)[1], "--terrain");
    if (!(*u)[2].empty()) check_seekable_output((*u)[2], "--boundaries");
    positioning::unpack_tiles((*u)[0], (*u)[1], (*u)[2]);
  });

  auto path = std::make_shared<std::string>();
  CLI::App* info = tiles->add_subcommand("info", "The tile file's header as JSON");
  info->add_option("tiles", *path, "Tile file")->required();
  info->callback([path, &global] {
    apply_global_options(global);
    std::cout << positioning::tile_header_json(*path) << '\n';
  });
}

}  // namespace umbra::cli

#include "voxel/voxel_job.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <new>
#include <nlohmann/json.hpp>
#include <optional>

#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "core/progress.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/map_observations.hpp"
#include "raster/footprints.hpp"
#include "raster/gdal_io.hpp"
#include "voxel/entropy_raster.hpp"
#include "voxel/footprint_heights.hpp"
#include "voxel/height_raster.hpp"
#include "voxel/octomap_io.hpp"
#include "voxel/rank_job.hpp"
#include "voxel/tile_sweep.hpp"
#include "voxel/voxel_map_dir.hpp"

namespace umbra::voxel {
namespace {

using Clock = SteadyClock;

std::uint64_t peak_rss_bytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024;  // Linux: kilobytes
}

// Without a budget: address space for every brick of the box, up to half the machine's memory
// (pages become memory only as bricks fill them), so that a growing map is not copied each
// time its arrays double (a seventh of a city run's first pass was that copying).
std::size_t unbudgeted_brick_reserve(const VoxelMap& map) {
  const VoxelKey lo = map.min_key(), hi = map.max_key();
  const double bricks = (double(hi.x) - lo.x + 8) * (double(hi.y) - lo.y + 8) *
                        (double(hi.z) - lo.z + 8) / BrickMap::kBrickVoxels;
  const double memory =
      static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGE_SIZE));
  const double cap = 0.5 * memory / BrickMap::kDenseBrickBytes;
  return static_cast<std::size_t>(std::max(0.0, std::min(bricks, cap)));
}

// Whether the rows' own sigmas are read: position samples without --position-sigma (the flag,
// when given, is every row's sigma: a command keeps its meaning on a table that carries the
// columns).
bool wants_row_sigmas(const PositionSampling& sampling) {
  return sampling.samples > 1 && !(sampling.sigma_h_m > 0 || sampling.sigma_v_m > 0);
}

// A table's sigma columns as numbers. A row with neither cell filled is refused, naming the
// table and the row.
RowSigmas row_sigmas(const VoxelJob& job, const std::filesystem::path& path,
                     const std::vector<gnss::TextColumn>& columns) {
  const auto& names = gnss::kReceiverSigmaColumns;
  if (!columns[0].found && !columns[1].found)
    fail(
        "{}: --position-samples {} needs the receivers' sigma: an {} column (and optionally {}) "
        "in the table, or --position-sigma",
        path.string(), job.sampling.samples, names[0], names[1]);
  const RowSigmas out = gnss::parse_receiver_sigmas(path, columns);
  for (std::size_t i = 0; i < out.h_m.size() || i < out.v_m.size(); ++i) {
    const bool h = i < out.h_m.size() && std::isfinite(out.h_m[i]);
    const bool v = i < out.v_m.size() && std::isfinite(out.v_m[i]);
    if (!h && !v)
      fail("{}: data row {}: no {} (nor {}) for --position-samples, and no --position-sigma",
           path.string(), i + 1, names[0], names[1]);
  }
  return out;
}

// One input's rays: a table of observations or a rays CSV; with `group`, this rank's share
// (of the table's rows, or of a rays CSV's rays, whose counts then are rank 0's).
RaySet read_rays(const VoxelJob& job, const std::filesystem::path& path, bool observations,
                 const RankGroup* group) {
  if (!observations) {
    RaySet set = read_ray_csv(path, job.volume, job.sensor.max_log_ratio);
    if (group != nullptr) {
      const auto [first, last] = share_of(set.rays.size(), *group);
      set.rays.erase(set.rays.begin() + static_cast<std::ptrdiff_t>(last), set.rays.end());
      set.rays.erase(set.rays.begin(), set.rays.begin() + static_cast<std::ptrdiff_t>(first));
      if (group->rank() != 0) set.inputs = set.outside = 0;
    }
    return set;
  }
  // The sigma columns are kept (as text, per row) only where they will be read.
  const bool own_sigma = wants_row_sigmas(job.sampling);
  std::vector<gnss::TextColumn> columns;
  if (own_sigma) columns = gnss::receiver_sigma_columns();
  const std::vector<gnss::Observation> obs =
      gnss::read_observations(path, nullptr, own_sigma ? &columns : nullptr);
  const RowSigmas sigmas = own_sigma ? row_sigmas(job, path, columns) : RowSigmas{};
  const gnss::MapObservations placed =
      gnss::place_observations(obs, job.volume.crs_wkt, path.string(), job.convergence_deg);
  const auto [first, last] = group != nullptr
                                 ? share_of(placed.size(), *group)
                                 : std::pair<std::size_t, std::size_t>{0, placed.size()};
  RaySet set = rays_from_observations(placed, job.volume, job.sensor, job.sampling, first, last,
                                      own_sigma ? &sigmas : nullptr);
  if (own_sigma) set.own_sigma = set.inputs;  // row_sigmas refused any row without one
  return set;
}

// This rank's share of an input, or, where any rank could not read it, that error on every
// rank (each reads every table, so a bad table fails them all the same way; a file some node
// cannot read fails only there, and must not leave the others waiting).
RaySet read_rays_agreed(const VoxelJob& job, const std::filesystem::path& path, bool observations,
                        RankGroup* group) {
  if (group == nullptr) return read_rays(job, path, observations, nullptr);
  RaySet set;
  std::string error;
  try {
    set = read_rays(job, path, observations, group);
  } catch (const Error& e) {
    error = e.what();
  }
  agree_on_error(*group, error);
  return set;
}

using Inputs = std::vector<std::pair<std::filesystem::path, bool>>;  // path, is a table

// --order tiles: every input's rays in order, cut into tiles and built tile by tile into the .uvx
// map (voxel/tile_sweep.hpp). A failure leaves the directory as it was (MapDirWrite).
void build_by_tiles(const VoxelJob& job, VoxelMap& map, ColumnEvidence* evidence,
                    const Inputs& inputs, VoxelSummary& s) {
  namespace fs = std::filesystem;
  std::vector<VoxelRay> rays;
  for (const auto& [path, is_observations] : inputs) {
    const auto t = Clock::now();
    RaySet set = read_rays(job, path, is_observations, nullptr);
    s.read_seconds += seconds_since(t);
    s.count_input(set);
    if (set.rays.empty()) log::warn("{}: none of its rays crosses the map's box", path.string());
    if (rays.empty())
      rays = std::move(set.rays);
    else
      rays.insert(rays.end(), set.rays.begin(), set.rays.end());
  }
  if (rays.empty()) return;
  const fs::path dir = job.map_output;
  MapDirWrite write(dir);
  map.rule = UpdateRule::octomap;
  map.clamp_min = job.update.octomap.clamp_min;
  map.clamp_max = job.update.octomap.clamp_max;
  std::vector<MapTileEntry> entries;
  const TileSweepStats swept =
      sweep_tiles(map, rays, job.update, evidence, dir, entries, job.memory_budget);
  rays = {};
  const auto t = Clock::now();
  const MapDirSummary written = write_voxel_map_manifest(map, dir, std::move(entries));
  write.commit();
  s.write_seconds += seconds_since(t);
  s.update.add(swept.update);
  s.order = RayOrder::tiles;
  s.tiles_built = swept.tiles;
  s.ray_pieces = swept.pieces;
  s.piece_bytes = swept.piece_bytes;
  s.tiles.peak_resident_bytes = swept.peak_tile_bytes;
  s.known_voxels = written.known_voxels;
  s.occupied_voxels = written.occupied_voxels;
  s.bricks = written.dense + written.uniform;
  s.uniform_bricks = written.uniform;
  s.map_bytes = swept.map_bytes;
  s.bytes_per_voxel = s.known_voxels ? static_cast<double>(s.map_bytes) / s.known_voxels : 0.0;
}

// The outputs read from the whole map in memory: OctoMap files, the slice, the entropy, and the
// column outputs (height raster and PNG, footprint heights).
void write_whole_map_outputs(const VoxelJob& job, const VoxelMap& map,
                             const ColumnEvidence& evidence, bool wants_columns, VoxelSummary& s) {
  const auto t = Clock::now();
  if (!job.map_output.empty() && is_octomap_path(job.map_output))
    write_octomap(map, job.map_output);
  if (!job.slice_png.empty()) write_slice_png(map, job.slice_northing, job.slice_png);
  if (!job.entropy.empty()) write_entropy_raster(map, job.entropy);
  if (wants_columns) {
    const HeightRaster heights = height_raster(map, evidence, job.update.initial_log_odds());
    if (!job.height_raster.empty()) write_height_raster(heights, job.height_raster);
    if (!job.height_png.empty())
      write_height_png(heights, job.volume.bounds.min[2], job.volume.bounds.max[2], job.height_png);
    if (!job.footprint_heights.empty()) {
      raster::FootprintFields fields;
      fields.height.clear();  // no height field is needed
      const raster::FootprintSet set = raster::read_footprints(job.footprints, fields);
      const std::vector<FootprintHeight> fh = footprint_heights(heights, set);
      std::vector<std::vector<double>> values;
      for (const FootprintHeight& f : fh) {
        values.push_back(
            {f.height_m, f.height_low_m, f.height_high_m, static_cast<double>(f.rays)});
        s.footprints_with_height += f.columns > 0;
      }
      s.footprints = fh.size();
      raster::annotate_footprints(job.footprints, job.footprint_heights, kFootprintHeightFields,
                                  values);
    }
  }
  s.write_seconds += seconds_since(t);
}

}  // namespace

const char* to_string(RayOrder order) {
  switch (order) {
    case RayOrder::automatic:
      return "auto";
    case RayOrder::rays:
      return "rays";
    case RayOrder::tiles:
      return "tiles";
  }
  return "?";
}

VoxelSummary run_voxel_job(const VoxelJob& job, kernels::Backend& backend, RankGroup* group) {
  const auto start = Clock::now();
  job.volume.validate("voxel");
  job.update.validate();
  if (!job.observations.empty() && job.volume.crs_wkt.empty())
    fail("voxel: observation tables need the map's CRS: give --crs or --like DSM.tif");
  if (job.sampling.samples > 1 && !(job.sampling.sigma_h_m > 0 || job.sampling.sigma_v_m > 0) &&
      job.observations.empty())
    fail("voxel: --position-samples {} needs --position-sigma (the receiver's sigma, m)",
         job.sampling.samples);
  if (!job.map_output.empty() && !is_voxel_map_dir(job.map_output) &&
      !is_octomap_path(job.map_output))
    fail("voxel: -o {}: the map is written as .bt, .ot (OctoMap) or .uvx (umbra's tiled map)",
         job.map_output.string());
  if (!job.map_output.empty() && is_octomap_path(job.map_output) && !job.volume.fits_octomap())
    fail(
        "voxel: -o {}: the box has voxels outside OctoMap's key range (32 768 voxels each side "
        "of the origin); move the origin into the area with --origin auto, or write a .uvx map",
        job.map_output.string());
  kernels::VoxelRayKernel& kernel = backend.get<kernels::VoxelRayKernel>();
  // The sweep runs on the host itself: with another backend asked for, the batches use it.
  const bool tiles_apply = job.update.rule == UpdateRule::octomap && group == nullptr &&
                           backend.name() == "cpu" && !job.map_output.empty() &&
                           is_voxel_map_dir(job.map_output) &&
                           (job.update_map.empty() || is_voxel_map_dir(job.update_map));
  if (job.order == RayOrder::tiles && !tiles_apply)
    fail(
        "voxel: --order tiles builds a .uvx map (-o NAME.uvx, --update-map a .uvx if any) with "
        "the octomap rule, on the CPU backend, in one process");
  const bool by_tiles =
      job.order == RayOrder::tiles || (job.order == RayOrder::automatic && tiles_apply);

  VoxelMap map;
  map.volume = job.volume;
  map.store = std::make_unique<TileStore>(job.memory_budget, job.swap_dir);
  // Under a budget the brick arrays never move: twice the budget's bricks of address space
  // (a batch may need more than the budget for a while).
  if (by_tiles) {
    // Only the tiles being built are in memory, each in its own buffer.
  } else if (job.memory_budget > 0)
    map.bricks.reserve_capacity(2 * job.memory_budget / BrickMap::kDenseBrickBytes);
  else
    try {
      map.bricks.reserve_capacity(unbudgeted_brick_reserve(map));
    } catch (const std::bad_alloc&) {
      // A system that will not promise the address space (strict overcommit): grow as needed.
    }
  std::optional<TileSharding> tiles;
  if (group != nullptr) tiles.emplace(map, group->size(), group->rank());
  if (!job.update_map.empty()) {
    // A rank reads only its own tiles when they are read lazily (rays never reach the others),
    // else it reads all and forgets the others'. Rank 0 reads all: the others' tiles reach it
    // at the end, and its store must not hold old copies of them.
    const bool lazy =
        by_tiles || (job.memory_budget > 0 && (group == nullptr || group->rank() != 0));
    if (is_voxel_map_dir(job.update_map))
      open_voxel_map_dir(job.update_map, map, lazy);
    else
      read_octomap(job.update_map, map);
    if (tiles) drop_other_ranks_tiles(map.bricks, *tiles);
    log::info("voxel: continuing {} ({} voxels)", job.update_map.string(), map.known_voxels());
  }
  // Rays per column are counted only for the outputs that use them.
  const bool wants_columns =
      !job.height_raster.empty() || !job.height_png.empty() || !job.footprint_heights.empty();
  ColumnEvidence evidence;
  if (wants_columns) evidence.reset(map);

  if (!job.entropy.empty()) check_entropy_raster(map, job.entropy);

  VoxelSummary s;
  if (group != nullptr) {
    s.ranks = group->size();
    if (group->rank() == 0)
      for (int k = 0; k < group->size(); ++k)
        log::info("voxel: rank {} of {} holds tiles {} (x_y, 256 x 256 voxels each)", k,
                  group->size(), tile_names(tiles->tiles_of_rank(k)));
  }
  const bool root = group == nullptr || group->rank() == 0;
  // The outputs that read the whole map from memory (on rank 0 of a split run).
  const bool whole_map = (!job.map_output.empty() && is_octomap_path(job.map_output)) ||
                         !job.slice_png.empty() || !job.entropy.empty() || wants_columns;
  // Split over ranks with only a .uvx to write, every rank writes its own tiles (no gather).
  const bool ranks_write_tiles =
      group != nullptr && !job.map_output.empty() && is_voxel_map_dir(job.map_output) && !whole_map;
  if (!job.map_output.empty() && is_voxel_map_dir(job.map_output))
    prepare_voxel_map_dir(job.map_output);  // before any rank writes a tile
  MapDirSummary written;
  // Inputs in the order given, each one update of the map the earlier ones left: adding a
  // table to a map equals building from both.
  Inputs inputs;
  for (const auto& p : job.observations) inputs.emplace_back(p, true);
  for (const auto& p : job.ray_files) inputs.emplace_back(p, false);
  const auto accumulate_inputs = [&] {
    for (const auto& [path, is_observations] : inputs) {
      auto t = Clock::now();
      RaySet set = read_rays_agreed(job, path, is_observations, group);
      s.read_seconds += seconds_since(t);
      s.count_input(set);
      std::span<const VoxelRay> rays = set.rays;
      HeldRays held;
      RankShare share;
      if (group != nullptr) {
        held = route_rays(set.rays, *tiles, *group);
        set.rays = {};
        share = {&*tiles, held.index, held.total, group};
        rays = held.rays;
        s.ray_copies += held.copies_sent;
      }
      const std::uint64_t total = group != nullptr ? held.total : rays.size();
      if (total == 0) {
        if (root) log::warn("{}: none of its rays crosses the map's box", path.string());
        continue;
      }
      std::optional<Progress> progress;
      if (root)
        progress.emplace(fmt::format("voxel {}", path.filename().string()),
                         total * static_cast<std::uint64_t>(job.update.rule == UpdateRule::noisy_or
                                                                ? job.update.passes
                                                                : 1));
      s.update.add(
          accumulate_rays(map, rays, job.update, kernel, wants_columns ? &evidence : nullptr,
                          progress ? &*progress : nullptr, group != nullptr ? &share : nullptr));
      if (progress) progress->finish();
    }
    if (group == nullptr) return;
    merge_ranks(map, wants_columns ? &evidence : nullptr, *tiles, *group, s, !ranks_write_tiles,
                peak_rss_bytes());
    if (!ranks_write_tiles) return;
    const auto t = Clock::now();
    written = write_rank_tiles(map, job.map_output, *tiles, *group);
    s.write_seconds = seconds_since(t);
  };
  if (by_tiles) {
    build_by_tiles(job, map, wants_columns ? &evidence : nullptr, inputs, s);
  } else if (group == nullptr) {
    accumulate_inputs();
  } else {
    // An error names the rank and its tiles (mpirun names the rank of one that died).
    try {
      accumulate_inputs();
    } catch (const AgreedInputError& e) {
      throw Error(e.what());
    } catch (const Error& e) {
      throw RankFailure(fmt::format("rank {} of {} (tiles {}): {}", group->rank(), group->size(),
                                    tile_names(tiles->tiles_of_rank(group->rank())), e.what()));
    }
  }
  if (s.rays == 0) fail("voxel: no ray crosses the map's box (check --bounds, --crs and --origin)");
  if (!root) {
    s.total_seconds = seconds_since(start);
    return s;
  }

  if (ranks_write_tiles) {
    s.known_voxels = written.known_voxels;
    s.occupied_voxels = written.occupied_voxels;
    s.bricks = written.dense + written.uniform;
    s.uniform_bricks = written.uniform;
    s.bytes_per_voxel = s.known_voxels ? static_cast<double>(s.map_bytes) / s.known_voxels : 0.0;
    s.tiles = map.store->stats();
    s.total_seconds = seconds_since(start);
    return s;
  }
  if (by_tiles) {
    if (whole_map) {
      log::info("voxel: reading the map back for the raster, slice and entropy outputs");
      VoxelMap built;
      built.volume = job.volume;
      open_voxel_map_dir(job.map_output, built, /*lazy=*/false);
      write_whole_map_outputs(job, built, evidence, wants_columns, s);
    }
    s.peak_rss_bytes = std::max(s.peak_rss_bytes, peak_rss_bytes());
    s.total_seconds = seconds_since(start);
    return s;
  }
  s.known_voxels = map.known_voxels();
  s.bricks = map.store->dense_bricks(map.bricks) + map.store->uniform_bricks(map.bricks);
  s.uniform_bricks = map.store->uniform_bricks(map.bricks);
  s.map_bytes = map.bricks.memory_bytes();
  s.bytes_per_voxel = s.known_voxels ? static_cast<double>(s.map_bytes) / s.known_voxels : 0.0;

  const auto t = Clock::now();
  bool counted = false;
  if (!job.map_output.empty() && is_voxel_map_dir(job.map_output)) {
    s.occupied_voxels = write_voxel_map_dir(map, job.map_output).occupied_voxels;
    counted = true;
  }
  if (whole_map && map.store->has_tiles_on_disk()) {
    log::info("voxel: reading the map's tiles back for the OctoMap, raster and slice outputs");
    map.store->load_all(map.bricks);
  }
  if (!counted) {
    std::atomic<std::uint64_t> occupied{0};
    map.store->for_each_tile_concurrently(
        map.bricks, [&](TileId, const BrickMap& b, const TileBricks& m) {
          occupied.fetch_add(occupied_voxels(b, m), std::memory_order_relaxed);
        });
    s.occupied_voxels = occupied.load();
  }
  s.tiles = map.store->stats();
  s.write_seconds = seconds_since(t);
  write_whole_map_outputs(job, map, evidence, wants_columns, s);
  s.peak_rss_bytes = std::max(s.peak_rss_bytes, peak_rss_bytes());
  s.total_seconds = seconds_since(start);
  return s;
}

void VoxelSummary::count_input(const RaySet& set) {
  inputs += set.inputs;
  rays += set.rays.size();
  rays_outside += set.outside;
  missing_signals += set.missing;
  own_sigma_inputs += set.own_sigma;
}

std::string VoxelSummary::json(const VoxelJob& job) const {
  nlohmann::ordered_json doc;
  doc["update"] = to_string(job.update.rule);
  doc["order"] = to_string(order);
  doc["soft"] = job.update.soft;
  doc["passes"] = update.passes;
  doc["sensor_model"] = to_string(job.sensor.kind);
  doc["resolution_m"] = job.volume.resolution;
  doc["bounds"] = {job.volume.bounds.min[0], job.volume.bounds.min[1], job.volume.bounds.min[2],
                   job.volume.bounds.max[0], job.volume.bounds.max[1], job.volume.bounds.max[2]};
  doc["origin"] = {job.volume.origin[0], job.volume.origin[1], job.volume.origin[2]};
  doc["crs"] = job.volume.crs_wkt.empty() ? "none" : raster::crs_name(job.volume.crs_wkt);
  doc["inputs"] = inputs;
  doc["rays"] = rays;
  doc["rays_outside"] = rays_outside;
  doc["missing_signals"] = missing_signals;
  doc["position_samples"] = job.sampling.samples;
  doc["observations_with_own_sigma"] = own_sigma_inputs;
  doc["voxel_updates"] = update.voxel_updates;
  doc["voxels_touched"] = update.voxels_touched;
  doc["known_voxels"] = known_voxels;
  doc["occupied_voxels"] = occupied_voxels;
  doc["bricks"] = bricks;
  doc["uniform_bricks"] = uniform_bricks;
  doc["memory_budget_bytes"] = job.memory_budget;
  doc["tiles_paged_out"] = tiles.tiles_paged_out;
  doc["tiles_read"] = tiles.tiles_read;
  doc["peak_resident_bytes"] = tiles.peak_resident_bytes;
  if (update.tile_group_builds > 0) {
    doc["tile_group_builds"] = update.tile_group_builds;
    doc["most_tile_groups"] = update.most_tile_groups;
  }
  if (order == RayOrder::tiles) {
    doc["tiles_built"] = tiles_built;
    doc["ray_pieces"] = ray_pieces;
    doc["piece_bytes"] = piece_bytes;
  }
  doc["map_bytes"] = map_bytes;
  doc["bytes_per_voxel"] = bytes_per_voxel;
  doc["peak_rss_bytes"] = peak_rss_bytes;
  doc["ranks"] = ranks;
  if (ranks > 1) {
    doc["ray_copies"] = ray_copies;
    doc["communication_bytes"] = communication_bytes;
  }
  if (!job.footprint_heights.empty()) {
    doc["footprints"] = footprints;
    doc["footprints_with_height"] = footprints_with_height;
  }
  doc["seconds"] = {{"read", read_seconds},
                    {"traverse", update.traverse_seconds},
                    {"kernel", update.kernel_seconds},
                    {"apply", update.apply_seconds},
                    {"write", write_seconds},
                    {"total", total_seconds}};
  return doc.dump(2);
}

}  // namespace umbra::voxel

#pragma once
// `umbra voxel` as one library call: read the rays (observation tables, ray CSVs), accumulate
// them into a new or existing map table by table, and write the outputs asked for.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kernels/backend.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/ranks.hpp"
#include "voxel/sensor_model.hpp"

namespace umbra::voxel {

// How the rays meet the map: `rays`, in batches against the whole map (every rule and backend,
// split over ranks; tiles paged to disk under --memory); `tiles`, each x/y tile built on its
// own from the rays' pieces in it (voxel/tile_sweep.hpp: the octomap rule on the CPU with a
// .uvx output, the same map in a fraction of the time and memory); `automatic`, tiles where
// they apply.
enum class RayOrder { automatic, rays, tiles };
const char* to_string(RayOrder order);

struct VoxelJob {
  std::vector<std::filesystem::path> observations;  // tables of `umbra obs` / `umbra simulate`
  std::vector<std::filesystem::path> ray_files;     // RAYS.csv
  MapVolume volume;
  std::optional<double> convergence_deg;  // fixed grid convergence (a --like DSM's)
  SensorModel sensor;
  UpdateSettings update;
  PositionSampling sampling;
  std::filesystem::path update_map;  // an existing .ot/.bt/.uvx to continue
  RayOrder order = RayOrder::automatic;
  // The bricks held in memory (0: no limit); the others page out by tiles to `swap_dir`.
  std::size_t memory_budget = 0;
  std::filesystem::path swap_dir;
  // Outputs (empty: not written).
  std::filesystem::path map_output;  // .bt, .ot or .uvx
  std::filesystem::path height_raster, height_png;
  std::filesystem::path slice_png;
  std::filesystem::path entropy;  // per-voxel posterior entropy, a band per layer
  double slice_northing = 0;
  std::filesystem::path footprints, footprint_heights;
};

struct VoxelSummary {
  std::uint64_t inputs = 0;  // observations and CSV rows read
  std::uint64_t rays = 0;    // rays cast (inside the box, with position samples)
  std::uint64_t rays_outside = 0;
  std::uint64_t missing_signals = 0;
  std::uint64_t own_sigma_inputs = 0;  // observations spread over their table row's sigma
  UpdateStats update;
  std::uint64_t known_voxels = 0, occupied_voxels = 0, bricks = 0, uniform_bricks = 0;
  TileStore::Stats tiles;
  double bytes_per_voxel = 0;
  std::uint64_t map_bytes = 0;
  std::uint64_t peak_rss_bytes = 0;
  double read_seconds = 0, write_seconds = 0, total_seconds = 0;
  std::uint64_t footprints = 0, footprints_with_height = 0;
  // --order tiles: the order taken, tiles built, ray pieces (one per ray and tile it crosses)
  // and the bytes of the pieces' lists (the tile buffers' peak is tiles.peak_resident_bytes).
  RayOrder order = RayOrder::rays;
  std::uint64_t tiles_built = 0, ray_pieces = 0, piece_bytes = 0;
  // Split over ranks (voxel/ranks.hpp): how many, the ray copies sent to them and the bytes
  // the ranks sent each other (rays, ray sums, tiles, evidence).
  int ranks = 1;
  std::uint64_t ray_copies = 0, communication_bytes = 0;
  std::string json(const VoxelJob& job) const;  // the --json document
  void count_input(const RaySet& set);          // an input's rows, rays and missing signals
};

// With `group`, this process is one of the group's ranks (voxel/ranks.hpp): it reads its
// share of every table, keeps the voxels of its tiles, and rank 0 gathers the map and writes
// every output (the same bytes as one process); the other ranks write nothing.
VoxelSummary run_voxel_job(const VoxelJob& job, kernels::Backend& backend,
                           RankGroup* group = nullptr);

}  // namespace umbra::voxel

// The octomap rule tile by tile (voxel/tile_sweep.hpp) against the batch path it must equal:
// the same .uvx bytes and the same rays per column over a map of many tiles (free, blocked,
// soft and weighted rays), the same when continuing an existing map, and refused for noisy-or.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include "core/error.hpp"
#include "kernels/backend.hpp"
#include "kernels/host_workers.hpp"
#include "tests/test_support.hpp"
#include "tests/voxel_street_rays.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/tile_file.hpp"
#include "voxel/tile_sweep.hpp"
#include "voxel/voxel_map_dir.hpp"

namespace umbra {
namespace {

using voxel::VoxelRay;

// Street rays (tests/voxel_street_rays.hpp) with evidence of every strength and some of half
// weight (position samples).
std::vector<VoxelRay> street_rays(int count, double side, std::uint32_t seed) {
  std::vector<VoxelRay> rays = test::street_rays(count, side, seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (VoxelRay& r : rays) {
    r.log_ratio *= static_cast<float>(0.25 + 1.5 * u(rng));
    r.weight = u(rng) < 0.2 ? 0.5f : 1.0f;
  }
  return rays;
}

// 0.5 m voxels: tiles of 128 m, so the 300 m area and its margin hold about 16 of them.
voxel::VoxelMap map_over(double side) {
  voxel::VoxelMap map;
  map.volume.bounds = {{-80, -80, 0}, {side + 80, side + 80, 40}};
  map.volume.resolution = 0.5;
  map.volume.centre_origin();
  return map;
}

// The batch path's map of the inputs, one after the other, written to `dir`.
voxel::MapDirSummary batch_map(const std::vector<std::vector<VoxelRay>>& inputs,
                               const voxel::UpdateSettings& s, voxel::ColumnEvidence* evidence,
                               const std::filesystem::path& dir) {
  const auto cpu = kernels::make_cpu_backend();
  voxel::VoxelMap map = map_over(300);
  if (evidence != nullptr) evidence->reset(map);
  for (const auto& rays : inputs)
    voxel::accumulate_rays(map, rays, s, cpu->get<kernels::VoxelRayKernel>(), evidence, nullptr);
  return voxel::write_voxel_map_dir(map, dir);
}

voxel::MapDirSummary swept_map(voxel::VoxelMap& map, const std::vector<VoxelRay>& rays,
                               const voxel::UpdateSettings& s, voxel::ColumnEvidence* evidence,
                               const std::filesystem::path& dir, voxel::TileSweepStats* stats,
                               std::size_t budget = 0) {
  map.rule = voxel::UpdateRule::octomap;
  map.clamp_min = s.octomap.clamp_min;
  map.clamp_max = s.octomap.clamp_max;
  std::vector<voxel::MapTileEntry> tiles;
  *stats = voxel::sweep_tiles(map, rays, s, evidence, dir, tiles, budget);
  return voxel::write_voxel_map_manifest(map, dir, std::move(tiles));
}

TEST(VoxelSweep, TilesGiveTheBatchPathsBytesAndColumnCounts) {
  test::TempDir tmp;
  const std::vector<VoxelRay> rays = street_rays(6000, 300, 31);
  for (const bool soft : {false, true}) {
    voxel::UpdateSettings s;
    s.rule = voxel::UpdateRule::octomap;
    s.soft = soft;
    s.batch_rays = 700;
    voxel::ColumnEvidence by_batches, by_tiles;
    const auto a = batch_map({rays}, s, &by_batches, tmp.path() / "batches.uvx");
    voxel::VoxelMap map = map_over(300);
    by_tiles.reset(map);
    voxel::TileSweepStats st;
    // A budget of one byte: one tile at a time (and a warning), the same map.
    const auto b = swept_map(map, rays, s, &by_tiles, tmp.path() / "tiles.uvx", &st, soft ? 1 : 0);
    EXPECT_GE(a.tiles, 16u);
    EXPECT_EQ(b.tiles, a.tiles);
    EXPECT_EQ(st.tiles, a.tiles);
    // One tile's buffer: 32 x 32 bricks x 11 layers (z 1.5 .. 41.5 m at 0.5 m: keys 3 .. 83,
    // bricks of 8) x 512 voxels x 4 bytes. Under the 1-byte budget one tile at a time.
    constexpr std::size_t kOneTile = 32 * 32 * 11 * 512 * 4;
    if (soft)
      EXPECT_EQ(st.peak_tile_bytes, kOneTile);
    else
      EXPECT_LE(st.peak_tile_bytes, kOneTile * kernels::host_worker_count());
    EXPECT_GT(st.pieces, rays.size() * 5 / 4);  // rays of up to 226 m across 128 m tiles
    EXPECT_EQ(b.known_voxels, a.known_voxels);
    EXPECT_EQ(st.update.voxels_touched, a.known_voxels);
    EXPECT_EQ(b.occupied_voxels, a.occupied_voxels);
    EXPECT_GT(a.occupied_voxels, 0u);
    EXPECT_LT(a.occupied_voxels, a.known_voxels);
    EXPECT_EQ(test::files_under(tmp.path() / "tiles.uvx"),
              test::files_under(tmp.path() / "batches.uvx"))
        << soft;
    EXPECT_EQ(by_tiles.rays, by_batches.rays);
    EXPECT_EQ(by_tiles.los, by_batches.los);
    EXPECT_EQ(by_tiles.blocked, by_batches.blocked);
    std::filesystem::remove_all(tmp.path() / "batches.uvx");
    std::filesystem::remove_all(tmp.path() / "tiles.uvx");
  }
}

// A map of one tile (200 m at 1 m, the benchmark box's size): its 16 cells are built in
// parallel, and the map is the batch path's at any thread count.
TEST(VoxelSweep, OneTilesCellsInParallelGiveTheBatchPathsBytes) {
  test::TempDir tmp;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<VoxelRay> rays;
  for (int i = 0; i < 4000; ++i) {  // at most 40 m up and 40 m out: inside the one tile
    const double x = 50 + 150 * u(rng), y = 50 + 150 * u(rng);
    const double az = 2 * M_PI * u(rng), el = (45 + 40 * u(rng)) * M_PI / 180;
    const double len = 40 * u(rng) / std::sin(el) + 1;
    rays.push_back(test::street_ray(x, y, az, el, len, u(rng) < 0.3 ? -2.0f : 2.0f));
  }
  const auto one_tile_map = [] {
    voxel::VoxelMap map;
    map.volume.bounds = {{0, 0, 0}, {255, 255, 50}};
    map.volume.resolution = 1;
    return map;
  };
  voxel::UpdateSettings s;
  s.rule = voxel::UpdateRule::octomap;
  const auto cpu = kernels::make_cpu_backend();
  voxel::VoxelMap batch = one_tile_map();
  voxel::accumulate_rays(batch, rays, s, cpu->get<kernels::VoxelRayKernel>(), nullptr, nullptr);
  const auto a = voxel::write_voxel_map_dir(batch, tmp.path() / "batches.uvx");
  EXPECT_EQ(a.tiles, 1u);
  for (const int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads));
    voxel::VoxelMap map = one_tile_map();
    voxel::TileSweepStats st;
    const auto dir = tmp.path() / ("tiles" + std::to_string(threads) + ".uvx");
    const auto b = swept_map(map, rays, s, nullptr, dir, &st);
    EXPECT_EQ(st.tiles, 1u);
    EXPECT_GT(st.pieces, rays.size() + rays.size() / 10);  // a piece per cell a ray crosses
    EXPECT_EQ(b.known_voxels, a.known_voxels);
    EXPECT_GT(a.occupied_voxels, 0u);
    EXPECT_EQ(test::files_under(dir), test::files_under(tmp.path() / "batches.uvx")) << threads;
  }
}

TEST(VoxelSweep, ContinuingAMapTileByTileEqualsBuildingFromBoth) {
  test::TempDir tmp;
  const std::vector<VoxelRay> first = street_rays(3000, 300, 41),
                              second = street_rays(1000, 150, 42);
  voxel::UpdateSettings s;
  s.rule = voxel::UpdateRule::octomap;
  batch_map({first, second}, s, nullptr, tmp.path() / "both.uvx");
  batch_map({first}, s, nullptr, tmp.path() / "first.uvx");
  // The second set reaches only some of the first's tiles: the others are carried over.
  voxel::VoxelMap map = map_over(300);
  voxel::open_voxel_map_dir(tmp.path() / "first.uvx", map, /*lazy=*/true);
  voxel::TileSweepStats st;
  swept_map(map, second, s, nullptr, tmp.path() / "first.uvx", &st);
  EXPECT_EQ(test::files_under(tmp.path() / "first.uvx"),
            test::files_under(tmp.path() / "both.uvx"));
  EXPECT_LT(st.update.voxels_touched, map.known_voxels());
}

TEST(VoxelSweep, TheNoisyOrRuleIsRefused) {
  test::TempDir tmp;
  voxel::VoxelMap map = map_over(300);
  voxel::UpdateSettings s;  // noisy-or
  std::vector<voxel::MapTileEntry> tiles;
  EXPECT_THROW(
      voxel::sweep_tiles(map, street_rays(10, 300, 1), s, nullptr, tmp.path() / "m.uvx", tiles),
      Error);
  EXPECT_FALSE(std::filesystem::exists(tmp.path() / "m.uvx"));
}

}  // namespace
}  // namespace umbra

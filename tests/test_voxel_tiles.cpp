// Uniform bricks, tile files, umbra's .uvx map and paging under a memory budget: a collapsed
// brick keeps its values; a tile file decodes to the voxels it was made from and re-encodes to
// the same bytes; a damaged or truncated one is refused naming the file; a map built under a
// budget small enough to page every tile out (and back) has the same bytes as one built in
// memory, under both rules; continuing a .uvx map lazily equals building from both inputs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <unordered_map>

#include "core/error.hpp"
#include "kernels/backend.hpp"
#include "tests/test_support.hpp"
#include "tests/voxel_street_rays.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/tile_file.hpp"
#include "voxel/voxel_map_dir.hpp"

namespace umbra {
namespace {

using voxel::BrickMap;
using voxel::VoxelKey;
using voxel::VoxelRay;

std::map<std::tuple<int, int, int>, std::uint32_t> dump(const BrickMap& b) {
  std::map<std::tuple<int, int, int>, std::uint32_t> out;
  b.for_each([&](const VoxelKey& k, float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    EXPECT_TRUE(out.emplace(std::tuple{k.x, k.y, k.z}, bits).second) << "voxel listed twice";
  });
  return out;
}

// The flat brick index against std::unordered_map under random inserts, finds and erases
// (erase shifts entries back: every key must stay reachable).
TEST(VoxelBricks, TheBrickIndexAgreesWithAStandardHashMap) {
  voxel::BrickIndex index;
  std::unordered_map<std::uint64_t, std::uint32_t> oracle;
  std::mt19937_64 rng(5);
  for (int step = 0; step < 200000; ++step) {
    const std::uint64_t key = rng() % 5000 * 0x10000001ull;  // collide in the low bits
    const int op = static_cast<int>(rng() % 3);
    if (op == 0) {
      const auto [value, inserted] = index.insert(key, static_cast<std::uint32_t>(step));
      const auto [it, oracle_inserted] = oracle.try_emplace(key, static_cast<std::uint32_t>(step));
      ASSERT_EQ(inserted, oracle_inserted);
      ASSERT_EQ(value, it->second);
    } else if (op == 1) {
      ASSERT_EQ(index.erase(key), oracle.erase(key) == 1);
    } else {
      const auto it = oracle.find(key);
      ASSERT_EQ(index.find(key), it == oracle.end() ? voxel::BrickIndex::kNone : it->second);
    }
    ASSERT_EQ(index.size(), oracle.size());
  }
  for (const auto& [key, value] : oracle) ASSERT_EQ(index.find(key), value);
}

TEST(VoxelBricks, AUniformBrickCollapsesToOneValueAndExpandsWithIt) {
  BrickMap b;
  // Brick at keys 32768..32775: all 512 voxels at -2; a second brick with one voxel unlike.
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        b.touch({32768 + x, 32768 + y, 32768 + z}) = -2.0f;
        b.touch({32776 + x, 32768 + y, 32768 + z}) = x == 3 && y == 2 && z == 1 ? 0.5f : -2.0f;
      }
  b.touch({32800, 32768, 32768}) = -2.0f;  // a brick that knows one voxel only
  const auto before = dump(b);
  const std::size_t slots_before = b.slots();
  EXPECT_EQ(b.collapse_uniform(), 1u);
  EXPECT_EQ(b.dense_bricks(), 2u);
  EXPECT_EQ(b.uniform_bricks(), 1u);
  EXPECT_EQ(b.known_voxels(), 512u + 512u + 1u);
  EXPECT_EQ(dump(b), before);
  ASSERT_NE(b.find({32770, 32771, 32772}), nullptr);
  EXPECT_EQ(*b.find({32770, 32771, 32772}), -2.0f);
  // A ray reaching it expands it: every voxel known at the value, one changed.
  b.touch({32769, 32768, 32768}) = 1.0f;
  EXPECT_EQ(b.uniform_bricks(), 0u);
  EXPECT_EQ(b.known_voxels(), 1025u);
  auto expected = before;
  expected[{32769, 32768, 32768}] = 0x3f800000u;
  EXPECT_EQ(dump(b), expected);
  // Slots are reused: the expansion took the collapsed brick's place.
  EXPECT_EQ(b.slots(), slots_before);
}

BrickMap sample_bricks() {
  BrickMap b;
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> key(32700, 32900);
  std::uniform_real_distribution<float> value(-3.0f, 3.0f);
  for (int i = 0; i < 3000; ++i) b.touch({key(rng), key(rng), 32768 + key(rng) % 40}) = value(rng);
  for (int z = 0; z < 8; ++z)
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) b.touch({33000 + x, 33000 + y, 32768 + z}) = -1.25f;
  b.collapse_uniform();
  return b;
}

TEST(VoxelTiles, ATileFileDecodesToItsVoxelsAndReencodesToTheSameBytes) {
  const BrickMap b = sample_bricks();
  ASSERT_EQ(b.uniform_bricks(), 1u);
  const auto tiles = voxel::group_by_tile(b);
  ASSERT_GT(tiles.size(), 1u);
  BrickMap all;
  std::uint64_t known = 0;
  for (const auto& [packed, members] : tiles) {
    const voxel::TileId id = voxel::TileId::unpack(packed);
    voxel::TileSummary s;
    const std::string bytes = voxel::encode_tile(b, id, members, false, &s);
    BrickMap one;
    const voxel::TileSummary d = voxel::decode_tile(bytes, "t.uvt", one, &id);
    EXPECT_EQ(d.known_voxels, s.known_voxels);
    EXPECT_EQ(d.crc32, s.crc32);
    EXPECT_EQ(voxel::encode_tile(one, id, voxel::group_by_tile(one).at(packed), false), bytes);
    voxel::decode_tile(bytes, "t.uvt", all, &id);
    known += s.known_voxels;
  }
  EXPECT_EQ(known, b.known_voxels());
  EXPECT_EQ(dump(all), dump(b));
}

TEST(VoxelTiles, ADamagedTruncatedOrNewerTileIsRefusedNamingTheFile) {
  const BrickMap b = sample_bricks();
  const auto tiles = voxel::group_by_tile(b);
  const auto& [packed, members] = *tiles.begin();
  const voxel::TileId id = voxel::TileId::unpack(packed);
  const std::string good = voxel::encode_tile(b, id, members, true);
  const auto refused = [&](std::string bytes, const std::string& what) {
    BrickMap into;
    try {
      voxel::decode_tile(bytes, "x/7_9.uvt", into, &id);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("x/7_9.uvt"), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
  };
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  refused(flipped, "checksum");
  refused(good.substr(0, good.size() - 5), "truncated");
  refused(good.substr(0, 30), "truncated");
  std::string newer = good;
  newer[8] = 2;  // version 2
  refused(newer, "version 2");
  refused("not a tile at all, but long enough to hold a header of 56 bytes.", "magic");
  const voxel::TileId other{id.x + 1, id.y};
  BrickMap into;
  EXPECT_THROW(voxel::decode_tile(good, "t", into, &other), Error);
}

voxel::VoxelMap map_over(double side, std::size_t budget, const std::filesystem::path& swap) {
  voxel::VoxelMap map;
  map.volume.bounds = {{-60, -60, 0}, {side + 60, side + 60, 42}};
  map.volume.resolution = 1.0;
  map.store = std::make_unique<voxel::TileStore>(budget, swap);
  return map;
}

class VoxelPaging : public ::testing::TestWithParam<voxel::UpdateRule> {};

TEST_P(VoxelPaging, AMapBuiltUnderABudgetHasTheBytesOfOneBuiltInMemory) {
  test::TempDir tmp;
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  // Ordered west to east, as a walk or a drive gives them: batches move across the tiles.
  std::vector<VoxelRay> rays = test::street_rays(4000, 600, 21);
  std::sort(rays.begin(), rays.end(),
            [](const VoxelRay& a, const VoxelRay& b) { return a.origin[0] < b.origin[0]; });
  voxel::UpdateSettings s;
  s.rule = GetParam();
  s.passes = 2;
  s.batch_rays = 250;  // 16 batches a pass, each reaching a few of the ~16 tiles
  voxel::VoxelMap memory = map_over(600, 0, {});
  voxel::accumulate_rays(memory, rays, s, kernel, nullptr, nullptr);
  // 1 byte: every tile the last batch did not use goes to disk between batches.
  voxel::VoxelMap paged = map_over(600, 1, tmp.path() / "swap");
  voxel::accumulate_rays(paged, rays, s, kernel, nullptr, nullptr);
  const voxel::TileStore::Stats& st = paged.store->stats();
  EXPECT_GE(st.tiles_paged_out, 10u);
  EXPECT_GE(st.tiles_read, 5u);
  EXPECT_TRUE(paged.store->has_tiles_on_disk());
  EXPECT_EQ(paged.known_voxels(), memory.known_voxels());
  EXPECT_LT(paged.bricks.known_voxels(), memory.bricks.known_voxels());

  const auto a = voxel::write_voxel_map_dir(memory, tmp.path() / "a.uvx");
  const auto b = voxel::write_voxel_map_dir(paged, tmp.path() / "b.uvx");
  EXPECT_EQ(a.known_voxels, memory.known_voxels());
  EXPECT_EQ(b.occupied_voxels, a.occupied_voxels);
  EXPECT_GT(a.tiles, 8u);
  EXPECT_EQ(test::files_under(tmp.path() / "a.uvx"), test::files_under(tmp.path() / "b.uvx"));
  // And voxel for voxel, once every tile is back in memory.
  paged.store->load_all(paged.bricks);
  EXPECT_EQ(dump(paged.bricks), dump(memory.bricks));
}

// Street rays in no order: every batch reaches every tile, so the batch path would hold the
// whole map at once. Under a third of it, noisy-OR's batches go tile group by tile group
// (voxel/tile_groups.hpp): the bricks in memory stay within the budget, and the map, its
// counts and its column evidence are those built in memory.
TEST(VoxelPaging, ANoisyOrBatchOverAMapLargerThanTheBudgetGoesTileGroupByTileGroup) {
  test::TempDir tmp;
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  const std::vector<VoxelRay> rays = test::street_rays(4000, 600, 21);
  voxel::UpdateSettings s;
  s.rule = voxel::UpdateRule::noisy_or;
  s.passes = 2;
  s.batch_rays = 2000;
  voxel::VoxelMap memory = map_over(600, 0, {});
  voxel::ColumnEvidence memory_columns;
  memory_columns.reset(memory);
  const voxel::UpdateStats in_memory =
      voxel::accumulate_rays(memory, rays, s, kernel, &memory_columns, nullptr);
  EXPECT_EQ(in_memory.most_tile_groups, 0u);
  const std::size_t whole = voxel::TileStore::resident_bytes(memory.bricks);
  const std::size_t budget = whole / 3;

  voxel::VoxelMap paged = map_over(600, budget, tmp.path() / "swap");
  voxel::ColumnEvidence paged_columns;
  paged_columns.reset(paged);
  const voxel::UpdateStats grouped =
      voxel::accumulate_rays(paged, rays, s, kernel, &paged_columns, nullptr);
  EXPECT_GE(grouped.most_tile_groups, 3u);
  EXPECT_GE(grouped.tile_group_builds, 2u * 2 * 2 * 3);  // 2 halves, 2 batches, 2 passes
  EXPECT_LE(paged.store->stats().peak_resident_bytes, budget);
  EXPECT_GT(paged.store->stats().tiles_read, 0u);
  EXPECT_EQ(grouped.voxel_updates, in_memory.voxel_updates);
  EXPECT_EQ(grouped.voxels_touched, in_memory.voxels_touched);
  EXPECT_EQ(paged_columns.rays, memory_columns.rays);
  EXPECT_EQ(paged_columns.los, memory_columns.los);
  EXPECT_EQ(paged_columns.blocked, memory_columns.blocked);

  voxel::write_voxel_map_dir(memory, tmp.path() / "a.uvx");
  voxel::write_voxel_map_dir(paged, tmp.path() / "b.uvx");
  EXPECT_EQ(test::files_under(tmp.path() / "a.uvx"), test::files_under(tmp.path() / "b.uvx"));
  paged.store->load_all(paged.bricks);
  EXPECT_EQ(dump(paged.bricks), dump(memory.bricks));
}

// Rays 5 999 voxels long through voxels held at -3.0935 log-odds (softplus 0.04434): each ray's
// softplus sum, 266 log-odds, is over kVoxelRaySumCap (2^31 fixed-point units, 128 log-odds) and
// just over 32 bits (256), while each tile group's part (a tile is 256 voxels: ~11 log-odds) is
// far under the cap. Gathered over 12 or more groups the sums must saturate as the whole
// batch's do (summed in 32 bits they would wrap to ~10 log-odds, and every ray would clear or
// blame its voxels): the map is the one built in memory, and every voxel keeps its value, since
// a ray whose other voxels surely hold a blocker says nothing of any one of them.
TEST(VoxelPaging, RaySumsThatSaturateOnlyOverSeveralTileGroupsGiveTheMapBuiltInMemory) {
  test::TempDir tmp;
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  const auto long_box = [&] {
    voxel::VoxelMap map;
    map.volume.bounds = {{0, 0, 0}, {6000, 16, 16}};
    map.volume.resolution = 1.0;
    map.store = std::make_unique<voxel::TileStore>(0, tmp.path() / "swap");
    return map;
  };
  // Along x at every (y, z) of the box, half saying free, half blocked; in 50 m pieces first,
  // which make every voxel known (and no brick uniform), then whole.
  std::vector<VoxelRay> pieces, rays;
  for (int y = 0; y < 16; ++y)
    for (int z = 0; z < 16; ++z) {
      VoxelRay r;
      r.log_ratio = (y + z) % 2 == 0 ? 1.5f : -2.0f;
      for (int x = 0; x < 6000; x += 50) {
        r.origin = {x + 0.5f, y + 0.5f, z + 0.5f};
        r.end = {x + 50.5f, y + 0.5f, z + 0.5f};
        pieces.push_back(r);
      }
      r.origin = {0.5f, y + 0.5f, z + 0.5f};
      r.end = {5999.5f, y + 0.5f, z + 0.5f};
      rays.push_back(r);
    }
  voxel::UpdateSettings s;
  s.rule = voxel::UpdateRule::noisy_or;
  s.passes = 1;
  constexpr float kBelief = -3.0935f;
  const auto saturated = [&] {
    voxel::VoxelMap map = long_box();
    voxel::accumulate_rays(map, pieces, s, kernel, nullptr, nullptr);
    EXPECT_EQ(map.bricks.uniform_bricks(), 0u);
    EXPECT_EQ(map.bricks.known_voxels(), 6000u * 16 * 16);
    for (float& v : map.bricks.values()) v = kBelief;
    return map;
  };
  voxel::VoxelMap memory = saturated();
  voxel::VoxelMap paged = saturated();
  const std::size_t budget = voxel::TileStore::resident_bytes(memory.bricks) / 12;
  paged.store = std::make_unique<voxel::TileStore>(budget, tmp.path() / "swap");

  voxel::accumulate_rays(memory, rays, s, kernel, nullptr, nullptr);
  const voxel::UpdateStats grouped =
      voxel::accumulate_rays(paged, rays, s, kernel, nullptr, nullptr);
  EXPECT_GE(grouped.most_tile_groups, 12u);
  EXPECT_GT(paged.store->stats().tiles_paged_out, 0u);
  paged.store->load_all(paged.bricks);
  const auto values = dump(memory.bricks);
  EXPECT_TRUE(dump(paged.bricks) == values);  // (1.5 M voxels: not printed)
  std::uint32_t bits;
  std::memcpy(&bits, &kBelief, sizeof bits);
  std::size_t kept = 0;
  for (const auto& [key, value] : values) kept += value == bits;
  EXPECT_EQ(kept, values.size());
}

INSTANTIATE_TEST_SUITE_P(Rules, VoxelPaging,
                         ::testing::Values(voxel::UpdateRule::octomap,
                                           voxel::UpdateRule::noisy_or));

TEST(VoxelMapDir, ContinuingAMapLazilyUnderABudgetEqualsBuildingFromBoth) {
  test::TempDir tmp;
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  const std::vector<VoxelRay> first = test::street_rays(1500, 400, 3),
                              second = test::street_rays(1500, 400, 4);
  voxel::UpdateSettings s;
  s.batch_rays = 300;
  voxel::VoxelMap both = map_over(400, 0, {});
  voxel::accumulate_rays(both, first, s, kernel, nullptr, nullptr);
  voxel::accumulate_rays(both, second, s, kernel, nullptr, nullptr);
  voxel::write_voxel_map_dir(both, tmp.path() / "both.uvx");

  voxel::VoxelMap a = map_over(400, 0, {});
  voxel::accumulate_rays(a, first, s, kernel, nullptr, nullptr);
  voxel::write_voxel_map_dir(a, tmp.path() / "step.uvx");
  voxel::VoxelMap b = map_over(400, 1, tmp.path() / "swap");
  voxel::open_voxel_map_dir(tmp.path() / "step.uvx", b, /*lazy=*/true);
  EXPECT_EQ(b.bricks.known_voxels(), 0u);
  EXPECT_EQ(b.known_voxels(), a.known_voxels());
  voxel::accumulate_rays(b, second, s, kernel, nullptr, nullptr);
  // Written over the map it was read from: the old tiles go only after the new manifest.
  voxel::write_voxel_map_dir(b, tmp.path() / "step.uvx");
  EXPECT_EQ(test::files_under(tmp.path() / "step.uvx"), test::files_under(tmp.path() / "both.uvx"));

  // A tile changed after the manifest was written is refused, naming it.
  const auto tiles = test::files_under(tmp.path() / "both.uvx");
  const std::string victim = std::next(tiles.begin())->first;  // a tile (manifest.json is first)
  ASSERT_NE(victim.find(".uvt"), std::string::npos);
  {
    std::fstream f(tmp.path() / "both.uvx" / victim,
                   std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(100);
    f.put('\x7f');
  }
  voxel::VoxelMap c = map_over(400, 0, {});
  try {
    voxel::open_voxel_map_dir(tmp.path() / "both.uvx", c, /*lazy=*/false);
    ADD_FAILURE() << "a damaged tile was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(victim.substr(6)), std::string::npos) << e.what();
  }
  // A different origin is refused: the keys would mean other places.
  voxel::VoxelMap d = map_over(400, 0, {});
  d.volume.origin = {1, 0, 0};
  EXPECT_THROW(voxel::open_voxel_map_dir(tmp.path() / "step.uvx", d, true), Error);
}

}  // namespace
}  // namespace umbra

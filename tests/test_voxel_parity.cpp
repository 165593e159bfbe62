// The Vulkan voxel ray kernels against the CPU's: the same map bit for bit under both update
// rules, through growing batches, and through the shipped binary. Skipped where Vulkan cannot
// run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "tests/test_backends.hpp"
#include "tests/test_support.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/tile_store.hpp"

namespace umbra {
namespace {

using voxel::VoxelRay;

std::vector<VoxelRay> rays(int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<VoxelRay> out;
  for (int i = 0; i < count; ++i) {
    const double x = 60 * u(rng), y = 60 * u(rng);
    const double az = 2 * M_PI * u(rng), el = (10 + 80 * u(rng)) * M_PI / 180;
    const double len = 10 + 50 * u(rng);
    VoxelRay r;
    r.origin = {static_cast<float>(x), static_cast<float>(y), 1.5f};
    r.end = {static_cast<float>(x + len * std::sin(az) * std::cos(el)),
             static_cast<float>(y + len * std::cos(az) * std::cos(el)),
             static_cast<float>(1.5 + len * std::sin(el))};
    r.log_ratio = static_cast<float>(-4.0 + 8.0 * u(rng));
    r.weight = u(rng) < 0.2 ? 0.25f : 1.0f;
    out.push_back(r);
  }
  return out;
}

std::vector<std::pair<std::uint64_t, std::uint32_t>> dump(const voxel::VoxelMap& map) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> out;
  map.bricks.for_each([&](const voxel::VoxelKey& k, float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    out.emplace_back((std::uint64_t(std::uint32_t(k.x)) << 40) ^
                         (std::uint64_t(std::uint32_t(k.y)) << 20) ^ std::uint32_t(k.z),
                     b);
  });
  std::sort(out.begin(), out.end());
  return out;
}

class VoxelParity : public ::testing::TestWithParam<voxel::UpdateRule> {};

TEST_P(VoxelParity, VulkanGivesTheCpusMapBitForBit) {
  std::unique_ptr<kernels::Backend> vulkan;
  UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, "vulkan");
  const auto cpu = kernels::make_cpu_backend();
  const std::vector<VoxelRay> r = rays(6000, 17);
  voxel::UpdateSettings s;
  s.rule = GetParam();
  s.soft = true;
  s.passes = 2;
  s.batch_rays = 700;  // batches of changing size and voxel count: the buffers grow
  std::vector<std::vector<std::pair<std::uint64_t, std::uint32_t>>> maps;
  for (kernels::Backend* b : {cpu.get(), vulkan.get()}) {
    voxel::VoxelMap map;
    map.volume.bounds = {{-60, -60, 0}, {120, 120, 60}};
    voxel::accumulate_rays(map, r, s, b->get<kernels::VoxelRayKernel>(), nullptr, nullptr);
    maps.push_back(dump(map));
  }
  ASSERT_GT(maps[0].size(), 20000u);
  ASSERT_EQ(maps[0].size(), maps[1].size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < maps[0].size(); ++i) differ += maps[0][i] != maps[1][i];
  EXPECT_EQ(differ, 0u);
}

INSTANTIATE_TEST_SUITE_P(Rules, VoxelParity,
                         ::testing::Values(voxel::UpdateRule::noisy_or, voxel::UpdateRule::octomap),
                         [](const auto& rule) {
                           return rule.param == voxel::UpdateRule::octomap ? "octomap" : "noisy_or";
                         });

// Noisy-OR under a budget of a byte, each tile its own group (voxel/tile_groups.hpp): the
// Vulkan kernel gathers each group's part of the rays' sums, then the deltas from the whole.
TEST(VoxelParityTiles, VulkanGivesTheCpusNoisyOrMapTileGroupByTileGroup) {
  std::unique_ptr<kernels::Backend> vulkan;
  UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, "vulkan");
  const auto cpu = kernels::make_cpu_backend();
  test::TempDir tmp;
  const std::vector<VoxelRay> r = rays(6000, 23);
  voxel::UpdateSettings s;
  s.passes = 2;
  s.batch_rays = 1500;
  voxel::VoxelMap in_memory;
  in_memory.volume.bounds = {{-60, -60, 0}, {120, 120, 60}};
  voxel::accumulate_rays(in_memory, r, s, cpu->get<kernels::VoxelRayKernel>(), nullptr, nullptr);
  voxel::VoxelMap grouped;
  grouped.volume.bounds = in_memory.volume.bounds;
  grouped.store = std::make_unique<voxel::TileStore>(1, tmp.path());
  const voxel::UpdateStats st = voxel::accumulate_rays(
      grouped, r, s, vulkan->get<kernels::VoxelRayKernel>(), nullptr, nullptr);
  EXPECT_EQ(st.most_tile_groups, 4u);  // the box reaches 2 x 2 tiles of 256 m
  grouped.store->load_all(grouped.bricks);
  const auto a = dump(in_memory), b = dump(grouped);
  ASSERT_GT(a.size(), 20000u);
  EXPECT_TRUE(a == b);
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(VoxelParityCli, BackendVulkanWritesTheCpusOt) {
  std::unique_ptr<kernels::Backend> vulkan;
  UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, "vulkan");
  test::TempDir dir;
  std::ofstream csv(dir / "rays.csv");
  csv << "x0,y0,z0,x1,y1,z1,p_los\n";
  for (const VoxelRay& r : rays(2000, 3))
    csv << r.origin[0] << ',' << r.origin[1] << ',' << r.origin[2] << ',' << r.end[0] << ','
        << r.end[1] << ',' << r.end[2] << ',' << 1.0 / (1.0 + std::exp(-r.log_ratio)) << '\n';
  csv.close();
  for (const char* backend : {"cpu", "vulkan"}) {
    const auto run = test::run_umbra(
        std::string("--backend ") + backend + " voxel --rays " + (dir / "rays.csv").string() +
        " --bounds -60,-60,0,120,120,60 -o " + (dir / (std::string(backend) + ".ot")).string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }
  const std::string a = file_bytes(dir / "cpu.ot"), b = file_bytes(dir / "vulkan.ot");
  EXPECT_GT(a.size(), 10000u);
  EXPECT_TRUE(a == b);
}

}  // namespace
}  // namespace umbra

// The voxel module against Debian's liboctomap, the oracle of the `octomap` mode: the same keys
// and ray traversals, and after the same free and blocked rays the same voxels with the same
// float log-odds, bit for bit.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <tuple>

#include "voxel/brick_map.hpp"
#include "voxel/octomap_ray.hpp"
#include "voxel/octomap_update.hpp"

namespace umbra {
namespace {

using voxel::VoxelKey;

std::uint32_t bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Receivers 1.5 m above the ground of a 200 x 200 x 100 m box, towards random azimuths and
// elevations above 10 degrees, 20..150 m long; a few receivers so that voxels near them are
// crossed often enough to clamp.
struct Ray {
  std::array<float, 3> origin, end;
  bool blocked;
};
std::vector<Ray> random_rays(int count, double blocked_share, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::array<float, 3>> receivers;
  for (int i = 0; i < 20; ++i)
    receivers.push_back(
        {static_cast<float>(-100 + 200 * u(rng)), static_cast<float>(-100 + 200 * u(rng)), 1.5f});
  std::vector<Ray> rays;
  for (int i = 0; i < count; ++i) {
    const auto& o = receivers[static_cast<std::size_t>(i) % receivers.size()];
    const double az = 2 * M_PI * u(rng), el = (10 + 80 * u(rng)) * M_PI / 180,
                 l = 20 + 130 * u(rng);
    rays.push_back({o,
                    {static_cast<float>(o[0] + l * std::cos(el) * std::sin(az)),
                     static_cast<float>(o[1] + l * std::cos(el) * std::cos(az)),
                     static_cast<float>(std::min(99.0, o[2] + l * std::sin(el)))},
                    u(rng) < blocked_share});
  }
  return rays;
}

TEST(VoxelOctomap, KeysAndRayTraversalsEqualLiboctomaps) {
  for (const double resolution : {1.0, 0.5, 0.25}) {
    octomap::OcTree tree(resolution);
    const voxel::OctomapGrid grid(resolution);
    for (const float x : {0.0f, -0.0f, 0.49999997f, 0.5f, -0.5f, -1e-7f, 37.25f, -12.75f}) {
      const octomap::OcTreeKey k = tree.coordToKey(octomap::point3d(x, x, x));
      EXPECT_EQ(grid.key(x), static_cast<voxel::AxisKey>(k[0])) << x << " at " << resolution;
    }
    octomap::KeyRay oracle;
    std::vector<VoxelKey> ours;
    std::size_t voxels = 0;
    for (const Ray& r : random_rays(3000, 0.0, 7)) {
      ASSERT_TRUE(tree.computeRayKeys(octomap::point3d(r.origin[0], r.origin[1], r.origin[2]),
                                      octomap::point3d(r.end[0], r.end[1], r.end[2]), oracle));
      grid.ray_keys(r.origin, r.end, ours);
      ASSERT_EQ(ours.size(), oracle.size());
      std::size_t i = 0;
      for (const octomap::OcTreeKey& k : oracle) {
        ASSERT_EQ(ours[i], (VoxelKey{k[0], k[1], k[2]})) << "voxel " << i << " of a ray";
        ++i;
      }
      voxels += ours.size();
    }
    EXPECT_GT(voxels, 3000u * 20u / resolution);  // the rays are long: real traversals
  }
}

// A walk resumed from the steps an earlier walk of the ray had taken (how --order tiles starts
// a ray's piece in each tile) crosses exactly the rest of liboctomap's traversal.
TEST(VoxelOctomap, AWalkResumedFromAnyStepCrossesTheRestOfLiboctomapsRay) {
  for (const double resolution : {1.0, 0.25}) {
    octomap::OcTree tree(resolution);
    const voxel::OctomapGrid grid(resolution);
    octomap::KeyRay oracle;
    std::size_t resumed = 0;
    for (const Ray& r : random_rays(400, 0.0, 9)) {
      ASSERT_TRUE(tree.computeRayKeys(octomap::point3d(r.origin[0], r.origin[1], r.origin[2]),
                                      octomap::point3d(r.end[0], r.end[1], r.end[2]), oracle));
      const std::vector<octomap::OcTreeKey> keys(oracle.begin(), oracle.end());
      std::vector<voxel::OctomapRayWalk::Steps> steps;
      voxel::OctomapRayWalk whole(grid, r.origin, r.end);
      if (whole.empty()) continue;
      do steps.push_back(whole.steps());
      while (whole.next());
      ASSERT_EQ(steps.size(), keys.size());
      for (std::size_t from = 0; from < keys.size(); from += 1 + from / 3) {
        voxel::OctomapRayWalk walk(grid, r.origin, r.end);
        walk.skip(steps[from]);
        for (std::size_t i = from;; ++i) {
          ASSERT_LT(i, keys.size());
          ASSERT_EQ(walk.key(), (VoxelKey{keys[i][0], keys[i][1], keys[i][2]}))
              << i << " from " << from;
          if (!walk.next()) {
            ASSERT_EQ(i + 1, keys.size());
            break;
          }
        }
        ++resumed;
      }
    }
    EXPECT_GT(resumed, 4000u);
  }
}

TEST(VoxelOctomap, FreeAndBlockedRaysGiveLiboctomapsVoxelsBitForBit) {
  for (const double blocked_share : {0.0, 0.3}) {
    const double resolution = 1.0;
    octomap::OcTree tree(resolution);
    const voxel::OctomapParameters p;
    // umbra's constants are liboctomap's defaults.
    EXPECT_EQ(bits(p.miss), bits(tree.getProbMissLog()));
    EXPECT_EQ(bits(p.hit), bits(tree.getProbHitLog()));
    EXPECT_EQ(bits(p.clamp_min), bits(tree.getClampingThresMinLog()));
    EXPECT_EQ(bits(p.clamp_max), bits(tree.getClampingThresMaxLog()));

    const voxel::OctomapGrid grid(resolution);
    voxel::BrickMap map;
    octomap::KeyRay oracle;
    std::vector<VoxelKey> keys;
    for (const Ray& r : random_rays(10000, blocked_share, 11)) {
      tree.computeRayKeys(octomap::point3d(r.origin[0], r.origin[1], r.origin[2]),
                          octomap::point3d(r.end[0], r.end[1], r.end[2]), oracle);
      for (const octomap::OcTreeKey& k : oracle) tree.updateNode(k, r.blocked);
      grid.ray_keys(r.origin, r.end, keys);
      voxel::add_along_ray(map, keys, r.blocked ? p.hit : p.miss, p);
    }
    // OctoMap's leaves, expanded from pruned nodes to the finest voxels.
    std::map<std::tuple<int, int, int>, std::uint32_t> expected;
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      const int side = 1 << (tree.getTreeDepth() - it.getDepth());
      const octomap::OcTreeKey k = it.getIndexKey();
      for (int dz = 0; dz < side; ++dz)
        for (int dy = 0; dy < side; ++dy)
          for (int dx = 0; dx < side; ++dx)
            expected[{k[0] + dx, k[1] + dy, k[2] + dz}] = bits(it->getLogOdds());
    }
    std::size_t clamped = 0, compared = 0;
    map.for_each([&](const VoxelKey& k, float v) {
      const auto e = expected.find({k.x, k.y, k.z});
      ASSERT_NE(e, expected.end()) << k.x << " " << k.y << " " << k.z;
      EXPECT_EQ(bits(v), e->second);
      clamped += v == p.clamp_min || v == p.clamp_max;
      ++compared;
    });
    EXPECT_EQ(compared, expected.size());  // the same leaf set
    EXPECT_EQ(map.known_voxels(), expected.size());
    EXPECT_GT(clamped, 100u);  // the clamping path is exercised
    // A brick holds at most 512 voxels; touched bricks are mostly well filled near receivers.
    EXPECT_LE(map.bricks() * voxel::BrickMap::kBrickVoxels, 512 * map.known_voxels());
  }
}

TEST(VoxelBrickMap, UnknownUntilTouchedAndKeysRoundTripAcrossZero) {
  voxel::BrickMap map;
  EXPECT_EQ(map.find({-1, 0, 5}), nullptr);
  map.touch({-1, 0, 5}) = 1.5f;
  map.touch({-8, -9, 70000}) = -0.5f;  // beyond OctoMap's 65 536 per axis
  ASSERT_NE(map.find({-1, 0, 5}), nullptr);
  EXPECT_EQ(*map.find({-1, 0, 5}), 1.5f);
  EXPECT_EQ(map.find({-2, 0, 5}), nullptr);  // same brick, unknown voxel
  EXPECT_EQ(map.known_voxels(), 2u);
  EXPECT_EQ(map.bricks(), 2u);
  std::map<std::tuple<int, int, int>, float> seen;
  map.for_each([&](const VoxelKey& k, float v) { seen[{k.x, k.y, k.z}] = v; });
  EXPECT_EQ(seen, (std::map<std::tuple<int, int, int>, float>{{{-1, 0, 5}, 1.5f},
                                                              {{-8, -9, 70000}, -0.5f}}));
  EXPECT_FALSE(voxel::OctomapGrid::octomap_range({-8, -9, 70000}));
}

}  // namespace
}  // namespace umbra

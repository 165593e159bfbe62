// The footprint crossing kernel: the CPU against a double-precision brute force (raster::
// first_entry and contains), and Vulkan against the CPU bit for bit. Vulkan is skipped where it
// cannot run.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include "kernels/cpu/footprint_rays.hpp"
#include "kernels/footprint_ray_kernel.hpp"
#include "raster/footprint_geometry.hpp"
#include "tests/test_backends.hpp"

namespace umbra {
namespace {

struct Scene {
  std::vector<raster::PlanPolygon> polygons;
  std::vector<float> boxes, edges, paths;
  std::vector<std::uint32_t> edge_first{0};
};

// Random convex-ish polygons (some with a courtyard hole) and paths from random points.
Scene scene(std::uint32_t seed, int footprints, int paths) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Scene s;
  for (int f = 0; f < footprints; ++f) {
    const double cx = 400 * u(rng), cy = 400 * u(rng), r = 5 + 20 * u(rng);
    const int n = 3 + static_cast<int>(6 * u(rng));
    std::vector<raster::Ring> rings(1);
    for (int k = 0; k <= n; ++k) {
      const double a = 2 * std::numbers::pi * (k % n) / n;
      rings[0].push_back({cx + r * std::sin(a), cy + r * std::cos(a)});
    }
    if (f % 5 == 0)
      rings.push_back({{cx - r / 4, cy - r / 4},
                       {cx + r / 4, cy - r / 4},
                       {cx + r / 4, cy + r / 4},
                       {cx - r / 4, cy + r / 4},
                       {cx - r / 4, cy - r / 4}});
    s.polygons.push_back(raster::make_plan_polygon(rings));
    const raster::PlanPolygon& p = s.polygons.back();
    s.boxes.insert(s.boxes.end(), {float(p.xmin), float(p.ymin), float(p.xmax), float(p.ymax)});
    double along = 0;
    for (const auto& ring : p.rings)
      for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
        const double len = std::hypot(ring[i + 1][0] - ring[i][0], ring[i + 1][1] - ring[i][1]);
        s.edges.insert(s.edges.end(), {float(ring[i][0]), float(ring[i][1]), float(ring[i + 1][0]),
                                       float(ring[i + 1][1]), float(along), float(len)});
        along += len;
      }
    s.edge_first.push_back(static_cast<std::uint32_t>(s.edges.size() / 6));
  }
  for (int i = 0; i < paths; ++i) {
    const double az = 2 * std::numbers::pi * u(rng);
    s.paths.insert(s.paths.end(), {float(400 * u(rng)), float(400 * u(rng)), float(std::sin(az)),
                                   float(std::cos(az)), float(50 + 400 * u(rng))});
  }
  return s;
}

struct Result {
  std::vector<std::uint32_t> count, footprint;
  std::vector<float> distance, perimeter;
};

Result cross(kernels::Backend& backend, const Scene& s) {
  const std::size_t n = s.paths.size() / 5, k = kFootprintRayCapacity;
  Result r{std::vector<std::uint32_t>(n), std::vector<std::uint32_t>(n * k),
           std::vector<float>(n * k), std::vector<float>(n * k)};
  backend.get<kernels::FootprintRayKernel>().cross({s.boxes, s.edge_first, s.edges}, s.paths,
                                                   {r.count, r.footprint, r.distance, r.perimeter});
  return r;
}

TEST(FootprintCrossings, CpuAgreesWithTheDoublePrecisionBruteForce) {
  const Scene s = scene(1, 60, 4000);
  const auto cpu = kernels::make_cpu_backend();
  const Result r = cross(*cpu, s);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < r.count.size(); ++i) {
    const float* p = &s.paths[i * 5];
    // Brute force: every footprint, nearest first.
    std::vector<std::pair<double, std::size_t>> expected;
    std::vector<double> perimeter(s.polygons.size());
    for (std::size_t f = 0; f < s.polygons.size(); ++f) {
      if (raster::contains(s.polygons[f], p[0], p[1])) {
        expected.push_back({0.0, f});
        perimeter[f] = -1;
        continue;
      }
      const raster::RayHit h = raster::first_entry(s.polygons[f], p[0], p[1], p[2], p[3]);
      if (h.kind == raster::RayHitKind::enters && h.distance_m <= p[4]) {
        expected.push_back({h.distance_m, f});
        perimeter[f] = h.perimeter_m;
      }
    }
    std::sort(expected.begin(), expected.end());
    ASSERT_EQ(r.count[i], expected.size()) << "path " << i;
    for (std::size_t k = 0; k < std::min<std::size_t>(expected.size(), kFootprintRayCapacity);
         ++k) {
      const std::size_t slot = i * kFootprintRayCapacity + k;
      if (k + 1 < expected.size() && expected[k + 1].first - expected[k].first < 1e-3) continue;
      EXPECT_EQ(r.footprint[slot], expected[k].second) << "path " << i;
      EXPECT_NEAR(r.distance[slot], expected[k].first, 2e-3);
      EXPECT_NEAR(r.perimeter[slot], perimeter[expected[k].second], 5e-3);
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000u);
}

// The CPU kernel's grid of footprint boxes (from kFootprintGridMin footprints) gives what
// testing every footprint gives, bit for bit: random paths, and the walk's hard cases — paths
// along the axes and the diagonals, starting on lattice lines, outside the footprints' extent,
// of length 0 — over a lattice of square footprints whose edges line up.
TEST(FootprintCrossings, GridLookupEqualsTestingEveryFootprint) {
  Scene s = scene(3, 400, 20000);
  for (int gx = 0; gx < 20; ++gx)
    for (int gy = 0; gy < 20; ++gy) {  // 10 m squares every 20 m, from (500, 0)
      const float x0 = 500.0f + 20.0f * gx, y0 = 20.0f * gy, x1 = x0 + 10.0f, y1 = y0 + 10.0f;
      s.boxes.insert(s.boxes.end(), {x0, y0, x1, y1});
      const float ring[5][2] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}, {x0, y0}};
      for (int e = 0; e < 4; ++e)
        s.edges.insert(s.edges.end(),
                       {ring[e][0], ring[e][1], ring[e + 1][0], ring[e + 1][1], 10.0f * e, 10.0f});
      s.edge_first.push_back(static_cast<std::uint32_t>(s.edges.size() / 6));
    }
  const float r = std::sqrt(0.5f);
  for (float start : {490.0f, 500.0f, 505.0f, 510.0f, 515.0f, 600.0f, 880.0f})
    for (const auto& dir : std::vector<std::array<float, 2>>{
             {1, 0}, {-1, 0}, {0, 1}, {0, -1}, {r, r}, {-r, r}, {r, -r}, {-r, -r}})
      for (float max_t : {0.0f, 15.0f, 500.0f})
        s.paths.insert(s.paths.end(), {start, start - 500.0f, dir[0], dir[1], max_t});
  const std::size_t n = s.paths.size() / 5, k = kFootprintRayCapacity;
  Result a{std::vector<std::uint32_t>(n), std::vector<std::uint32_t>(n * k),
           std::vector<float>(n * k), std::vector<float>(n * k)};
  Result b = a;
  const kernels::FootprintEdges fp{s.boxes, s.edge_first, s.edges};
  kernels::cpu::cross_footprints(fp, s.paths, {a.count, a.footprint, a.distance, a.perimeter},
                                 true);
  kernels::cpu::cross_footprints(fp, s.paths, {b.count, b.footprint, b.distance, b.perimeter},
                                 false);
  ASSERT_EQ(a.count, b.count);
  std::size_t crossings = 0;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < std::min<std::size_t>(a.count[i], k); ++j, ++crossings) {
      const std::size_t slot = i * k + j;
      ASSERT_EQ(a.footprint[slot], b.footprint[slot]) << "path " << i;
      ASSERT_EQ(std::memcmp(&a.distance[slot], &b.distance[slot], 4), 0) << "path " << i;
      ASSERT_EQ(std::memcmp(&a.perimeter[slot], &b.perimeter[slot], 4), 0) << "path " << i;
    }
  EXPECT_GT(crossings, 20000u);
}

TEST(FootprintCrossings, VulkanGivesTheCpusCrossingsBitForBit) {
  std::unique_ptr<kernels::Backend> vulkan;
  UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, "vulkan");
  const auto cpu = kernels::make_cpu_backend();
  const Scene s = scene(2, 160, 20000);
  const Result a = cross(*cpu, s), b = cross(*vulkan, s);
  ASSERT_EQ(a.count, b.count);
  for (std::size_t i = 0; i < a.count.size(); ++i)
    for (std::size_t k = 0; k < std::min<std::size_t>(a.count[i], kFootprintRayCapacity); ++k) {
      const std::size_t slot = i * kFootprintRayCapacity + k;
      ASSERT_EQ(a.footprint[slot], b.footprint[slot]);
      ASSERT_EQ(std::memcmp(&a.distance[slot], &b.distance[slot], 4), 0);
      ASSERT_EQ(std::memcmp(&a.perimeter[slot], &b.perimeter[slot], 4), 0);
    }
}

}  // namespace
}  // namespace umbra

// The voxel update rules and their maths, against hand-computed and double-precision values:
// the shared exp2/log2 polynomials, the noisy-OR delta of a ray, OctoMap's ordered clamping, the
// independence of the noisy-OR map from thread count and ray order inside a batch, the LOD1
// column estimator, ray clipping and the sensor models.
#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <tuple>

#include "core/error.hpp"
#include "gnss/rinex_nav.hpp"
#include "kernels/backend.hpp"
#include "kernels/host_workers.hpp"
#include "kernels/voxel_common.h"
#include "tests/test_support.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/height_raster.hpp"
#include "voxel/rays.hpp"
#include "voxel/sensor_fit.hpp"
#include "voxel/sensor_model.hpp"

namespace umbra {
namespace {

using voxel::VoxelRay;

TEST(VoxelMaths, PolynomialExp2AndLog2AreAccurate) {
  double worst_exp = 0, worst_log = 0;
  for (float x = -30.0f; x <= 30.0f; x += 0.01337f) {
    const double e = std::exp2(static_cast<double>(x));
    worst_exp = std::max(worst_exp, std::fabs(umbra_exp2(x) - e) / e);
  }
  for (float x = 1e-6f; x < 1e6f; x *= 1.0123f)
    worst_log = std::max(worst_log, std::fabs(umbra_log2(x) - std::log2(static_cast<double>(x))));
  EXPECT_LT(worst_exp, 5e-7);
  EXPECT_LT(worst_log, 5e-6);  // float rounding of log2(x) near |log2 x| = 20
  EXPECT_NEAR(umbra_softplus(0.0f), std::log(2.0), 1e-6);
  EXPECT_NEAR(umbra_softplus(-4.59512f), std::log1p(std::exp(-4.59512)), 1e-6);
  EXPECT_EQ(umbra_softplus(40.0f), 40.0f);
}

// The noisy-OR delta against its formula in double: voxel k of a ray with others' occupancies q.
TEST(VoxelMaths, NoisyOrDeltaIsTheExactMarginal) {
  const std::vector<double> q = {0.01, 0.2, 0.6, 0.05};
  for (const double r : {0.05, 0.5, 3.0, 20.0}) {
    for (std::size_t k = 0; k < q.size(); ++k) {
      double others_free = 1.0, others = 0.0;
      for (std::size_t j = 0; j < q.size(); ++j)
        if (j != k) {
          others_free *= 1.0 - q[j];
          others +=
              static_cast<double>(umbra_softplus(static_cast<float>(std::log(q[j] / (1 - q[j])))));
        }
      // P(z | k occupied) = L_B; P(z | k free) = L_F F + L_B (1 - F); their log ratio.
      const double expected = -std::log(r * others_free + (1.0 - others_free));
      const std::int32_t fixed =
          umbra_noisy_or_delta(static_cast<float>(others), static_cast<float>(r - 1.0), 1.0f);
      EXPECT_NEAR(fixed / 65536.0, expected, 2e-5) << "r " << r << " k " << k;
    }
  }
  // A certain free ray with every other voxel free clears the voxel by log(r).
  EXPECT_NEAR(umbra_noisy_or_delta(0.0f, 19.0f, 1.0f) / 65536.0, -std::log(20.0), 2e-5);
  // Weight scales the delta.
  EXPECT_EQ(umbra_noisy_or_delta(0.3f, -0.9f, 0.5f),
            static_cast<std::int32_t>(std::nearbyint(
                0.5f * (umbra_noisy_or_delta(0.3f, -0.9f, 1.0f) / 65536.0f) * 65536.0f)));
}

// The fixed-point ray sum: any split of a ray into parts (the voxels each MPI rank holds) sums
// to the whole ray's S bit for bit, saturation included, and the delta from fixed-point sums is
// the exact marginal of the double formula.
TEST(VoxelMaths, FixedPointRaySumsSplitExactlyAndGiveTheMarginal) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> l(-6.9f, 6.9f);
  for (int trial = 0; trial < 200; ++trial) {
    // Long rays saturate (2^31 units is 128 log-odds: ~40 voxels near +6.9, ~150 at random).
    const std::size_t n = 1 + static_cast<std::size_t>(trial) * 3;
    std::vector<std::uint32_t> s(n);
    std::uint32_t whole = 0;
    double exact = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const float li = l(rng);
      s[i] = umbra_softplus_fixed(li);
      whole = umbra_ray_sum_add(whole, s[i]);
      exact += std::log1p(std::exp(static_cast<double>(li)));
    }
    // Three parts, interleaved as tiles along a ray are, summed as the ranks' sums are.
    std::uint64_t parts[3] = {0, 0, 0};
    std::uint32_t part_sum[3] = {0, 0, 0};
    for (std::size_t i = 0; i < n; ++i)
      part_sum[(i / 7) % 3] = umbra_ray_sum_add(part_sum[(i / 7) % 3], s[i]);
    for (int k = 0; k < 3; ++k) parts[k] = part_sum[k];
    const std::uint64_t combined =
        std::min<std::uint64_t>(parts[0] + parts[1] + parts[2], kVoxelRaySumCap);
    ASSERT_EQ(combined, whole) << n;
    if (whole < kVoxelRaySumCap) {
      EXPECT_NEAR(whole / 16777216.0, exact, 1e-5 + 1e-7 * static_cast<double>(n)) << n;
      const double r = 0.2;
      const double others = exact - s[0] / 16777216.0;
      const double expected = -std::log(1.0 + (r - 1.0) * std::exp(-others));
      EXPECT_NEAR(
          umbra_noisy_or_delta_fixed(whole, s[0], static_cast<float>(r - 1.0), 1.0f) / 65536.0,
          expected, 3e-5)
          << n;
    } else {
      // Saturated only past 128 log-odds, and then the delta is that of "every other voxel
      // certainly occupied".
      EXPECT_GT(exact, 127.99) << n;
      EXPECT_EQ(umbra_noisy_or_delta_fixed(whole, s[0], -0.8f, 1.0f),
                umbra_noisy_or_delta(200.0f, -0.8f, 1.0f));
    }
  }
}

std::vector<VoxelRay> street_rays(int count, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<VoxelRay> rays;
  for (int i = 0; i < count; ++i) {
    const double x = 5 + 30 * u(rng), y = 5 + 30 * u(rng);
    const double az = 2 * M_PI * u(rng), el = (15 + 70 * u(rng)) * M_PI / 180;
    const double len = 30;
    VoxelRay r;
    r.origin = {static_cast<float>(x), static_cast<float>(y), 1.5f};
    r.end = {static_cast<float>(x + len * std::sin(az) * std::cos(el)),
             static_cast<float>(y + len * std::cos(az) * std::cos(el)),
             static_cast<float>(1.5 + len * std::sin(el))};
    r.log_ratio = u(rng) < 0.3 ? -2.5f : 2.5f;
    rays.push_back(r);
  }
  return rays;
}

voxel::VoxelMap empty_map() {
  voxel::VoxelMap map;
  map.volume.bounds = {{-40, -40, 0}, {80, 80, 40}};
  map.volume.resolution = 1.0;
  return map;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> dump(const voxel::VoxelMap& map) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  map.bricks.for_each([&](const voxel::VoxelKey& k, float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    out.emplace_back(static_cast<std::uint32_t>(k.x) * 65536u * 256u ^
                         static_cast<std::uint32_t>(k.y) * 65536u ^ static_cast<std::uint32_t>(k.z),
                     b);
  });
  std::sort(out.begin(), out.end());
  return out;
}

TEST(VoxelNoisyOr, SameMapAtAnyThreadCountAndRayOrderInsideABatch) {
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  std::vector<VoxelRay> rays = street_rays(3000, 5);
  voxel::UpdateSettings s;
  s.passes = 2;
  s.batch_rays = 1000;
  voxel::VoxelMap a = empty_map();
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    voxel::accumulate_rays(a, rays, s, kernel, nullptr, nullptr);
  }
  voxel::VoxelMap b = empty_map();
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    // Each batch of 1000 reversed: the same rays against the same frozen beliefs.
    for (std::size_t first = 0; first < rays.size(); first += 1000)
      std::reverse(rays.begin() + static_cast<std::ptrdiff_t>(first),
                   rays.begin() + static_cast<std::ptrdiff_t>(first + 1000));
    voxel::accumulate_rays(b, rays, s, kernel, nullptr, nullptr);
  }
  const auto da = dump(a), db = dump(b);
  ASSERT_GT(da.size(), 1000u);
  EXPECT_EQ(da, db);
}

// While a batch is numbered the map holds the batch's numbers in its voxels' values: a kernel
// that throws must leave every voxel the log-odds it had before that batch.
TEST(VoxelNoisyOr, AKernelThatThrowsLeavesTheMapsValuesAsBeforeTheBatch) {
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  // The CPU kernel for the first `good` calls, then a failure (a device lost, a rank gone).
  struct FailingKernel : kernels::VoxelRayKernel {
    kernels::VoxelRayKernel& inner;
    int good;
    FailingKernel(kernels::VoxelRayKernel& k, int n) : inner(k), good(n) {}
    void noisy_or(const kernels::VoxelRayBatch& batch, const kernels::NoisyOrRays& rays,
                  std::span<const float> belief, std::span<std::int64_t> delta,
                  const kernels::RaySumExchange* exchange) override {
      if (good-- <= 0) fail("the device was lost");
      inner.noisy_or(batch, rays, belief, delta, exchange);
    }
    void octomap(const kernels::VoxelRayBatch& batch, std::span<const float> update, float lo,
                 float hi, std::span<float> belief) override {
      inner.octomap(batch, update, lo, hi, belief);
    }
  };
  const std::vector<VoxelRay> rays = street_rays(2000, 9);
  voxel::UpdateSettings s;
  s.passes = 1;
  s.batch_rays = 1000;
  // The first batch alone, and the same map when the second batch's kernel call throws.
  voxel::VoxelMap first = empty_map();
  voxel::accumulate_rays(first, std::span<const VoxelRay>(rays).first(1000), s, kernel, nullptr,
                         nullptr);
  voxel::VoxelMap failed = empty_map();
  FailingKernel failing(kernel, 1);
  EXPECT_THROW(voxel::accumulate_rays(failed, rays, s, failing, nullptr, nullptr), Error);
  // The second batch made new voxels known (at the prior); every voxel of the first batch's
  // map holds its value, and none holds a batch number.
  using Values = std::map<std::tuple<int, int, int>, float>;
  const auto values = [](const voxel::VoxelMap& map) {
    Values out;
    map.bricks.for_each([&](const voxel::VoxelKey& k, float v) { out[{k.x, k.y, k.z}] = v; });
    return out;
  };
  const Values before = values(first), after = values(failed);
  ASSERT_GT(before.size(), 1000u);
  ASSERT_GT(after.size(), before.size());
  const float prior = s.initial_log_odds();
  std::size_t kept = 0;
  for (const auto& [key, value] : after) {
    const auto it = before.find(key);
    if (it == before.end()) {
      EXPECT_EQ(value, prior);
    } else {
      EXPECT_EQ(value, it->second);
      ++kept;
    }
  }
  EXPECT_EQ(kept, before.size());
}

// The octomap rule against a serial loop over rays and their voxels (OctoMap's updateNode order),
// with 1, 2 and 3 workers: each worker applies the incidences of its own voxels (its runs).
TEST(VoxelOctomapRule, AnyWorkerCountGivesTheSerialLoopsValues) {
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  const std::vector<VoxelRay> rays = street_rays(3000, 9);
  voxel::UpdateSettings s;
  s.rule = voxel::UpdateRule::octomap;
  s.batch_rays = 700;
  const voxel::OctomapGrid grid(1.0);
  std::map<std::tuple<voxel::AxisKey, voxel::AxisKey, voxel::AxisKey>, float> serial;
  std::vector<voxel::VoxelKey> keys;
  std::uint64_t serial_updates = 0;
  for (const VoxelRay& r : rays) {
    grid.ray_keys(r.origin, r.end, keys);
    const float u = r.log_ratio >= 0.0f ? s.octomap.miss : s.octomap.hit;
    serial_updates += keys.size();
    for (const voxel::VoxelKey& k : keys) {
      float& v = serial[{k.x, k.y, k.z}];
      v = std::clamp(v + u, s.octomap.clamp_min, s.octomap.clamp_max);
    }
  }
  ASSERT_GT(serial.size(), 20000u);
  for (const int workers : {1, 2, 3}) {
    // An arena of that many threads (3 on a 2-core machine too: not a power of two, so the
    // owner's modulo path), under a limit of as many.
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(workers));
    tbb::task_arena arena(workers);
    voxel::VoxelMap map = empty_map();
    voxel::UpdateStats stats;
    arena.execute([&] {
      ASSERT_EQ(kernels::host_worker_count(), static_cast<std::size_t>(workers));
      stats = voxel::accumulate_rays(map, rays, s, kernel, nullptr, nullptr);
    });
    EXPECT_EQ(map.bricks.known_voxels(), serial.size()) << workers << " workers";
    EXPECT_EQ(stats.voxels_touched, serial.size()) << workers << " workers";
    EXPECT_EQ(stats.voxel_updates, serial_updates) << workers << " workers";
    std::size_t differing = 0;
    for (const auto& [k, v] : serial) {
      const float* got = map.bricks.find({std::get<0>(k), std::get<1>(k), std::get<2>(k)});
      if (got == nullptr || std::memcmp(got, &v, sizeof v) != 0) ++differing;
    }
    EXPECT_EQ(differing, 0u) << workers << " workers";
  }
}

TEST(VoxelNoisyOr, ABlockedRayIsExplainedByTheVoxelsFreeRaysLeftUncleared) {
  // Rays along x through the voxels of row y = 0.5: two free ones (strongly LOS) over x 0..5,
  // then, in the next batch, a blocked one over x 0..10.
  const auto cpu = kernels::make_cpu_backend();
  auto& kernel = cpu->get<kernels::VoxelRayKernel>();
  std::vector<VoxelRay> rays(3);
  rays[0].origin = rays[1].origin = rays[2].origin = {0.5f, 0.5f, 0.5f};
  rays[0].end = rays[1].end = {5.5f, 0.5f, 0.5f};
  rays[2].end = {10.5f, 0.5f, 0.5f};
  rays[0].log_ratio = rays[1].log_ratio = 5.0f;
  rays[2].log_ratio = -3.0f;
  voxel::UpdateSettings s;
  s.passes = 1;
  s.batch_rays = 2;  // the free rays first, then the blocked one against their result
  voxel::VoxelMap cleared = empty_map(), map = empty_map();
  voxel::accumulate_rays(cleared, std::span(rays).first(2), s, kernel, nullptr, nullptr);
  voxel::accumulate_rays(map, rays, s, kernel, nullptr, nullptr);
  const voxel::OctomapGrid grid(1.0);
  const auto value = [&](const voxel::VoxelMap& m, float x) {
    return *m.bricks.find(grid.key({x, 0.5f, 0.5f}));
  };
  const float prior = s.initial_log_odds();
  // Two free rays in one batch, each against the prior: 2 * -log(1 + (e^5 - 1) 0.99^4).
  const double free_delta = -std::log(1.0 + (std::exp(5.0) - 1.0) * std::pow(0.99, 4));
  for (float x = 0.5f; x < 5.0f; x += 1.0f)
    EXPECT_NEAR(value(cleared, x), std::max(prior + 2 * free_delta, -6.9), 1e-4) << x;
  // The blocked ray: voxel k's delta is -log(1 + (e^-3 - 1) F_-k), F_-k over the cleared voxels
  // 0..4 and the prior ones 6..9 (for k = 5).
  double others_free = std::pow(0.99, 4);
  for (float x = 0.5f; x < 5.0f; x += 1.0f) others_free /= 1.0 + std::exp(value(cleared, x));
  EXPECT_NEAR(value(map, 5.5f) - prior, -std::log(1.0 + (std::exp(-3.0) - 1.0) * others_free),
              1e-4);
  // It raises the uncleared voxels well above the cleared ones (P 0.1 against 0.01).
  for (float x = 5.5f; x < 10.0f; x += 1.0f) EXPECT_GT(value(map, x), prior + 2.0f) << x;
  for (float x = 0.5f; x < 5.0f; x += 1.0f) EXPECT_LT(value(map, x), value(map, 5.5f) - 2.0f) << x;
}

TEST(VoxelOctomapRule, SoftScalesHitAndMissByTheRayProbabilities) {
  const auto cpu = kernels::make_cpu_backend();
  voxel::VoxelMap map = empty_map();
  VoxelRay r;
  r.origin = {0.5f, 0.5f, 0.5f};
  r.end = {3.5f, 0.5f, 0.5f};
  r.log_ratio = std::log(3.0f);  // P(LOS) = 0.75
  voxel::UpdateSettings s;
  s.rule = voxel::UpdateRule::octomap;
  s.soft = true;
  voxel::accumulate_rays(map, std::span(&r, 1), s, cpu->get<kernels::VoxelRayKernel>(), nullptr,
                         nullptr);
  const voxel::OctomapParameters p;
  const float expected = 0.75f * p.miss + 0.25f * p.hit;
  EXPECT_NEAR(*map.bricks.find(voxel::OctomapGrid(1.0).key({1.5f, 0.5f, 0.5f})), expected, 1e-6);
  EXPECT_EQ(map.bricks.known_voxels(), 3u);  // start voxel in, end voxel out
}

TEST(VoxelHeights, TheLod1StepMaximisesTheSummedEvidenceBelowIt) {
  voxel::VoxelMap map = empty_map();
  map.volume.bounds = {{0, 0, 0}, {2, 1, 20}};
  const voxel::OctomapGrid grid(1.0);
  const float prior = -2.0f;
  // Column x 0: evidence +1 at z 0..7, +0.3 at 8, -0.5 at 9, +0.2 at 10, -3 above: the best step
  // is the top of z 8 (sum 8.3; z 10 gives 8.0). Column x 1: all evidence negative: the floor.
  const float ev0[] = {1, 1, 1, 1, 1, 1, 1, 1, 0.3f, -0.5f, 0.2f, -3, -3, -3};
  for (int z = 0; z < 14; ++z) {
    map.bricks.touch(grid.key({0.5f, 0.5f, z + 0.5f})) = prior + ev0[z];
    map.bricks.touch(grid.key({1.5f, 0.5f, z + 0.5f})) = prior - 1.0f;
  }
  voxel::ColumnEvidence e;
  e.reset(map);
  ASSERT_EQ(e.width, 2);
  ASSERT_EQ(e.height, 1);
  e.rays = {5, 7};
  e.los = {3, 7};
  e.blocked = {2, 0};
  const voxel::HeightRaster h = voxel::height_raster(map, e, prior);
  EXPECT_FLOAT_EQ(h.height[0], 9.0f);
  // Within 1 of 8.3: steps at 8 (z 7 top, 8.0), 9 (8.3), 10 (7.8 no), 11 (8.0): band 8 .. 11.
  EXPECT_FLOAT_EQ(h.low[0], 8.0f);
  EXPECT_FLOAT_EQ(h.high[0], 11.0f);
  EXPECT_FLOAT_EQ(h.height[1], 0.0f);
  EXPECT_EQ(h.rays[1], 7u);
  EXPECT_EQ(h.blocked[0], 2u);
}

TEST(VoxelRays, ClippingKeepsThePartInsideTheBox) {
  const voxel::Box3 box{{0, 0, 0}, {10, 10, 10}};
  const auto span = voxel::clip_ray({-5, 5, 5}, {1, 0, 0}, box);
  ASSERT_TRUE(span);
  EXPECT_DOUBLE_EQ((*span)[0], 5.0);
  EXPECT_DOUBLE_EQ((*span)[1], 15.0);
  EXPECT_FALSE(voxel::clip_ray({-5, 5, 5}, {-1, 0, 0}, box));
  EXPECT_FALSE(voxel::clip_ray({-5, 20, 5}, {1, 0, 0}, box));
}

// Position samples: each observation's rays start at its receiver plus sigma times the same
// standard normal draws (keyed by row and seed), so a row's own sigma scales exactly the offsets
// the flag's sigma gives, a sigma of 0 keeps every sample on the receiver, and a row without a
// value takes the flag's.
TEST(VoxelRays, PositionSamplesTakeEachRowsOwnSigma) {
  gnss::MapObservations obs;
  for (int i = 0; i < 2; ++i) {
    obs.receiver.push_back(static_cast<std::uint32_t>(i));
    obs.grid_az_deg.push_back(45);
    obs.el_deg.push_back(45);
    obs.tan_el.push_back(1);
    obs.cn0_dbhz.push_back(45);
    obs.received.push_back(1);
    obs.time.push_back(0);
    obs.x.push_back(50.0 - 20 * i);
    obs.y.push_back(50.0 - 20 * i);
    obs.z.push_back(1.5);
    obs.convergence_deg.push_back(0);
  }
  voxel::MapVolume volume;
  volume.bounds = {{0, 0, -10}, {100, 100, 50}};  // room below the receivers for vertical draws
  const voxel::SensorModel model;
  voxel::PositionSampling sampling;
  sampling.samples = 8;
  sampling.sigma_h_m = 2;
  sampling.seed = 3;
  const voxel::RaySet flag = voxel::rays_from_observations(obs, volume, model, sampling);
  voxel::PositionSampling vertical = sampling;
  vertical.sigma_v_m = 1;  // the draws a row's own 1 m of vertical sigma must give
  const voxel::RaySet flag_v = voxel::rays_from_observations(obs, volume, model, vertical);
  voxel::RowSigmas rows;
  rows.h_m = {4, 0};
  rows.v_m = {1, NAN};
  const voxel::RaySet own =
      voxel::rays_from_observations(obs, volume, model, sampling, 0, SIZE_MAX, &rows);
  rows.h_m = {NAN, NAN};
  rows.v_m.clear();
  const voxel::RaySet empty =
      voxel::rays_from_observations(obs, volume, model, sampling, 0, SIZE_MAX, &rows);
  ASSERT_EQ(flag.rays.size(), 16u);
  ASSERT_EQ(own.rays.size(), 16u);
  ASSERT_EQ(empty.rays.size(), 16u);
  double spread = 0;
  for (std::size_t r = 0; r < 16; ++r) {
    const std::size_t row = r / 8;
    const double rx = obs.x[row], ry = obs.y[row];
    const auto& f = flag.rays[r].origin;
    const auto& o = own.rays[r].origin;
    EXPECT_EQ(flag.rays[r].weight, 0.125f);
    EXPECT_EQ(f[2], 1.5f) << r;  // no vertical sigma from the flag
    if (row == 0) {
      // sigma 4 against the flag's 2: twice the offset, and 1 m of vertical sigma.
      EXPECT_NEAR(o[0] - rx, 2 * (f[0] - rx), 1e-4) << r;
      EXPECT_NEAR(o[1] - ry, 2 * (f[1] - ry), 1e-4) << r;
      EXPECT_EQ(o[2], flag_v.rays[r].origin[2]) << r;
      EXPECT_NE(o[2], 1.5f) << r;
      spread += std::abs(f[0] - rx);
    } else {
      EXPECT_EQ(o[0], static_cast<float>(rx)) << r;  // sigma 0: on the receiver
      EXPECT_EQ(o[1], static_cast<float>(ry)) << r;
      EXPECT_EQ(o[2], 1.5f) << r;
    }
    EXPECT_EQ(empty.rays[r].origin, f) << r;  // no value: the flag's sigma
  }
  EXPECT_GT(spread, 1.0);  // the flag's samples do spread
}

TEST(VoxelSensorModel, LogisticAndMixtureGiveTheRightSignsAndValues) {
  voxel::SensorModel m;
  // The 4PL at the midpoint: P = (upper + lower) / 2 = 0.5 -> log ratio 0.
  const double el = 30.0;
  const double los = m.los_cn0_dbhz(el);
  EXPECT_NEAR(los, 25.2 + 14.5 * 0.5, 1e-9);
  EXPECT_NEAR(m.log_ratio(los + m.logistic_midpoint_db, el), 0.0, 1e-9);
  const double p = 0.05 + 0.9 / (1 + std::exp(-0.8 * 5.0));
  EXPECT_NEAR(m.log_ratio(los, el), std::log(p / (1 - p)), 1e-9);
  EXPECT_NEAR(m.missing_log_ratio(), std::log(0.1 / 0.9), 1e-12);
  m.kind = voxel::SensorKind::mixture;
  EXPECT_GT(m.log_ratio(los, el), 2.0);          // a LOS-strength signal: free
  EXPECT_LT(m.log_ratio(los - 12.0, el), -1.0);  // 12 dB down: blocked
  EXPECT_NEAR(m.missing_log_ratio(), std::log(0.02 / 0.5), 1e-12);
  // Stronger than the LOS curve: as LOS-like as on it (not a Rician tail).
  EXPECT_EQ(m.log_ratio(los + 40.0, el), m.log_ratio(los, el));
  EXPECT_EQ(m.log_ratio(los - 60.0, el), -m.max_log_ratio);  // clamped
}

TEST(VoxelSensorModel, ConfigErrorsNameTheFileAndKey) {
  test::TempDir dir;
  const auto path = dir / "s.json";
  std::ofstream(path) << R"({"logistic_slope_per_db": -1})";
  try {
    voxel::read_sensor_model(path);
    FAIL() << "accepted a negative slope";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("logistic_slope_per_db"), std::string::npos) << e.what();
  }
  std::ofstream(path) << R"({"modle": "mixture"})";
  EXPECT_THROW(voxel::read_sensor_model(path), Error);
  std::ofstream(path) << R"({"model": "mixture", "rician_k_db": 8})";
  const voxel::SensorModel m = voxel::read_sensor_model(path);
  EXPECT_EQ(m.kind, voxel::SensorKind::mixture);
  EXPECT_EQ(m.rician_k_db, 8.0);
}

// Labels drawn from a known 4PL of the C/N0 excess: the fit recovers it, and its accuracy is the
// best a classifier can have on those labels (within sampling noise).
TEST(VoxelSensorFit, RecoversAKnownFourParameterLogistic) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const voxel::SensorModel truth_curve;  // the LOS curve
  std::vector<voxel::LabelledSignal> rows;
  const auto p_los = [](double x) { return 0.03 + 0.94 / (1.0 + std::exp(-1.2 * (x + 4.0))); };
  for (int i = 0; i < 40000; ++i) {
    voxel::LabelledSignal s;
    s.el_deg = 10 + 80 * u(rng);
    const double x = -20 + 30 * u(rng);
    s.cn0_dbhz = truth_curve.los_cn0_dbhz(s.el_deg) + x;
    s.los = u(rng) < p_los(x);
    rows.push_back(s);
  }
  for (int i = 0; i < 2000; ++i) {  // missing signals, 20 % of them LOS
    voxel::LabelledSignal s;
    s.received = false;
    s.cn0_dbhz = NAN;
    s.los = u(rng) < 0.2;
    rows.push_back(s);
  }
  const voxel::SensorFit fit = voxel::fit_sensor(rows, voxel::SensorModel{});
  EXPECT_NEAR(fit.logistic.logistic_slope_per_db, 1.2, 0.15);
  EXPECT_NEAR(fit.logistic.logistic_midpoint_db, -4.0, 0.3);
  EXPECT_NEAR(fit.logistic.logistic_upper, 0.97, 0.02);
  EXPECT_NEAR(fit.logistic.logistic_lower, 0.03, 0.02);
  EXPECT_NEAR(fit.logistic.missing_p_los, 0.2, 0.03);
  // The Bayes classifier's accuracy on these labels: mean of max(p, 1 - p) over x and the
  // missing rows (which it calls blocked).
  double bayes = 0;
  for (int k = 0; k < 3000; ++k) {
    const double x = -20 + 30 * (k + 0.5) / 3000.0;
    bayes += std::max(p_los(x), 1 - p_los(x)) / 3000.0;
  }
  bayes = (bayes * 40000 + 0.8 * 2000) / 42000;
  EXPECT_NEAR(fit.logistic_score.accuracy(), bayes, 0.01);
  EXPECT_EQ(fit.rows, 42000u);
}

// The real labels of smartLoc's export: every signal classified by the fitted 4PL written out
// here (LOS iff P(LOS | x) >= 0.5, x the C/N0 over the LOS curve at its elevation) gives the
// confusion counts the fit reports, for the fitted curve and for the starting model alike.
TEST(VoxelSensorFit, SmartlocAccuraciesAreThoseOfTheCurvesWrittenOut) {
  gnss::BroadcastOrbits orbits;
  orbits.add(gnss::read_rinex_nav(test::data_dir() / "gnss/smartloc_berlin/brdc1580.16n"));
  orbits.add(gnss::read_rinex_nav(test::data_dir() / "gnss/smartloc_berlin/brdc1580.16g"));
  orbits.finish();
  const std::vector<voxel::LabelledSignal> rows = voxel::read_smartloc_signals(
      test::data_dir() / "gnss/smartloc_berlin/tu_chemnitz_berlin_1_raw.csv", orbits);
  ASSERT_EQ(rows.size(), 511u);
  const voxel::SensorModel start;
  const voxel::SensorFit fit = voxel::fit_sensor(rows, start);
  const auto counts = [&](const voxel::SensorModel& m) {
    voxel::ModelScore c;
    for (const voxel::LabelledSignal& r : rows) {
      const double x =
          r.cn0_dbhz - (m.los_cn0_horizon_dbhz + (m.los_cn0_zenith_dbhz - m.los_cn0_horizon_dbhz) *
                                                     std::sin(r.el_deg * std::numbers::pi / 180.0));
      const double p =
          m.logistic_lower +
          (m.logistic_upper - m.logistic_lower) /
              (1.0 + std::exp(-m.logistic_slope_per_db * (x - m.logistic_midpoint_db)));
      const bool says_los = p >= 0.5;
      ++(r.los ? (says_los ? c.los_as_los : c.los_as_blocked)
               : (says_los ? c.blocked_as_los : c.blocked_as_blocked));
    }
    return c;
  };
  for (const auto& [model, reported] :
       {std::pair{fit.logistic, fit.logistic_score}, std::pair{start, voxel::score(start, rows)}}) {
    const voxel::ModelScore mine = counts(model);
    EXPECT_EQ(reported.los_as_los, mine.los_as_los);
    EXPECT_EQ(reported.los_as_blocked, mine.los_as_blocked);
    EXPECT_EQ(reported.blocked_as_los, mine.blocked_as_los);
    EXPECT_EQ(reported.blocked_as_blocked, mine.blocked_as_blocked);
  }
  // The fit classifies these labels better than the phone model it starts from.
  EXPECT_GT(fit.logistic_score.accuracy(), voxel::score(start, rows).accuracy());
}

}  // namespace
}  // namespace umbra

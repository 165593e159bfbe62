// umbra's voxel ray accumulation against liboctomap on the same ray sets, alternated A/B in one
// run (docs/benchmarks.md): receivers 1.5 m above the ground of a 200 x 200 x 100 m box at 1 m,
// satellites at random azimuths and elevations above 10 degrees, rays clipped to the box.
//   OctoMap: computeRayKeys + updateNode per voxel (the same update umbra's octomap mode does),
//            and insertRay (its own free ray + occupied end point, timing only);
//   umbra:   accumulate_rays, octomap rule (1 and 2 threads), noisy-OR (1 and 2 threads);
//   DDA:     OctoMap's computeRayKeys against umbra's ray_keys, voxels per second.
// Identical-result check: umbra's octomap-mode voxels against liboctomap's, bit for bit.
//   voxel_vs_octomap [--rays N]... [--repeat R] (default 100000 1000000, 3)
#include <octomap/OcTree.h>
#include <sys/resource.h>
#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_reduce.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <numbers>
#include <string>
#include <tuple>
#include <vector>

#include "core/allocator_tuning.hpp"
#include "core/counter_rng.hpp"
#include "core/elapsed.hpp"
#include "kernels/backend.hpp"
#include "voxel/accumulate.hpp"

namespace {

using namespace umbra;
using Clock = std::chrono::steady_clock;

std::vector<voxel::VoxelRay> make_rays(std::size_t count, double blocked_share) {
  const CounterRng rng(7);
  voxel::MapVolume v;
  v.bounds = {{0, 0, 0}, {200, 200, 100}};
  const voxel::Box3 box = v.local_bounds();
  std::vector<voxel::VoxelRay> rays;
  rays.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::array<double, 3> p{rng.uniform(1, i) * 200.0, rng.uniform(2, i) * 200.0, 1.5};
    const double az = rng.uniform(3, i) * 2 * std::numbers::pi;
    const double el = (10.0 + 80.0 * rng.uniform(4, i)) * std::numbers::pi / 180.0;
    const std::array<double, 3> d{std::sin(az) * std::cos(el), std::cos(az) * std::cos(el),
                                  std::sin(el)};
    const auto span = voxel::clip_ray(p, d, box);
    voxel::VoxelRay r;
    for (int k = 0; k < 3; ++k) {
      r.origin[k] = static_cast<float>(p[k]);
      r.end[k] = static_cast<float>(p[k] + (*span)[1] * d[k]);
    }
    r.log_ratio = rng.uniform(5, i) < blocked_share ? -3.0f : 3.0f;
    rays.push_back(r);
  }
  return rays;
}

struct Timing {
  std::vector<double> seconds;
  std::uint64_t updates = 0;
  double bytes_per_voxel = 0;
  double median() const {
    std::vector<double> s = seconds;
    std::sort(s.begin(), s.end());
    return s[s.size() / 2];
  }
};

std::uint64_t peak_rss() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::uint64_t>(u.ru_maxrss) * 1024;
}

using Dump = std::map<std::tuple<int, int, int>, std::uint32_t>;
std::uint32_t bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

double octomap_update_run(const std::vector<voxel::VoxelRay>& rays, std::uint64_t& updates,
                          double& bytes_per_voxel, Dump* dump) {
  octomap::OcTree tree(1.0);
  octomap::KeyRay keys;
  updates = 0;
  const auto t = Clock::now();
  for (const voxel::VoxelRay& r : rays) {
    tree.computeRayKeys(octomap::point3d(r.origin[0], r.origin[1], r.origin[2]),
                        octomap::point3d(r.end[0], r.end[1], r.end[2]), keys);
    const bool occupied = r.log_ratio < 0;
    for (const octomap::OcTreeKey& k : keys) tree.updateNode(k, occupied);
    updates += keys.size();
  }
  const double s = seconds_since(t);
  std::size_t voxels = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int side = 1 << (tree.getTreeDepth() - it.getDepth());
    voxels += static_cast<std::size_t>(side) * side * side;
    if (dump != nullptr) {
      const octomap::OcTreeKey k = it.getIndexKey();
      for (int dz = 0; dz < side; ++dz)
        for (int dy = 0; dy < side; ++dy)
          for (int dx = 0; dx < side; ++dx)
            (*dump)[{k[0] + dx, k[1] + dy, k[2] + dz}] = bits(it->getLogOdds());
    }
  }
  bytes_per_voxel = static_cast<double>(tree.memoryUsage()) / static_cast<double>(voxels);
  return s;
}

double octomap_insert_ray_run(const std::vector<voxel::VoxelRay>& rays) {
  octomap::OcTree tree(1.0);
  const auto t = Clock::now();
  for (const voxel::VoxelRay& r : rays)
    tree.insertRay(octomap::point3d(r.origin[0], r.origin[1], r.origin[2]),
                   octomap::point3d(r.end[0], r.end[1], r.end[2]));
  return seconds_since(t);
}

double umbra_run(const std::vector<voxel::VoxelRay>& rays, voxel::UpdateRule rule, int threads,
                 kernels::Backend& backend, std::uint64_t& updates, double& bytes_per_voxel,
                 Dump* dump) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  voxel::VoxelMap map;
  map.volume.bounds = {{0, 0, 0}, {200, 200, 100}};
  voxel::UpdateSettings s;
  s.rule = rule;
  s.passes = 1;
  s.batch_rays = 1 << 16;
  const auto t = Clock::now();
  const voxel::UpdateStats stats = voxel::accumulate_rays(
      map, rays, s, backend.get<kernels::VoxelRayKernel>(), nullptr, nullptr);
  const double sec = seconds_since(t);
  updates = stats.voxel_updates;
  bytes_per_voxel = static_cast<double>(map.bricks.memory_bytes()) /
                    static_cast<double>(map.bricks.known_voxels());
  if (dump != nullptr)
    map.bricks.for_each([&](const voxel::VoxelKey& k, float v) {
      (*dump)[{k.x, k.y, k.z}] = bits(v);
    });
  return sec;
}

// The machine's own limit for two threads: the DDA alone over the rays in parallel, each thread
// counting into its own total (no shared writes, little memory traffic). Two vCPUs of a VM are
// not two free cores: on this one two independent processes ran at 1.73-1.99x one.
double parallel_dda_run(const std::vector<voxel::VoxelRay>& rays, int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                            static_cast<std::size_t>(threads));
  const voxel::OctomapGrid grid(1.0);
  const auto t = Clock::now();
  const std::size_t total = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, rays.size(), 256), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& range, std::size_t sum) {
        std::vector<voxel::VoxelKey> keys;
        for (std::size_t r = range.begin(); r != range.end(); ++r) {
          grid.ray_keys(rays[r].origin, rays[r].end, keys);
          for (const voxel::VoxelKey& k : keys) sum += static_cast<std::size_t>(k.z & 1);
        }
        return sum;
      },
      std::plus<>());
  const double sec = seconds_since(t);
  if (total == 0) std::fprintf(stderr, "no voxels\n");
  return sec;
}

void dda(const std::vector<voxel::VoxelRay>& rays) {
  octomap::OcTree tree(1.0);
  octomap::KeyRay keys;
  std::uint64_t n = 0;
  auto t = Clock::now();
  for (const voxel::VoxelRay& r : rays) {
    tree.computeRayKeys(octomap::point3d(r.origin[0], r.origin[1], r.origin[2]),
                        octomap::point3d(r.end[0], r.end[1], r.end[2]), keys);
    n += keys.size();
  }
  const double octomap_s = seconds_since(t);
  const voxel::OctomapGrid grid(1.0);
  std::vector<voxel::VoxelKey> ours;
  std::uint64_t m = 0;
  t = Clock::now();
  for (const voxel::VoxelRay& r : rays) {
    grid.ray_keys(r.origin, r.end, ours);
    m += ours.size();
  }
  const double umbra_s = seconds_since(t);
  std::printf(
      "| DDA only (1 thread) | %zu | %.1f M voxels/s (OctoMap computeRayKeys) | %.1f M voxels/s "
      "(umbra ray_keys) | %.2fx | %s |\n",
      rays.size(), n / octomap_s / 1e6, m / umbra_s / 1e6, (m / umbra_s) / (n / octomap_s),
      n == m ? "same voxel count" : "DIFFERENT");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes;
  int repeats = 3;
  CLI::App app(
      "umbra's voxel ray accumulation against liboctomap on the same rays, alternated A/B "
      "(docs/benchmarks.md)");
  app.add_option("--rays", sizes, "A ray set's size, repeatable (default 100000 and 1000000)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{100000000}));
  app.add_option("--repeat", repeats, "Alternated runs per set, the medians reported")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  if (sizes.empty()) sizes = {100000, 1000000};
  tune_allocator_for_tiles();  // the allocator settings of the umbra process
  const auto cpu = kernels::make_cpu_backend();
  std::printf(
      "Box 200 x 200 x 100 m at 1 m, receivers 1.5 m above ground, elevations 10..90 deg, 30 %% "
      "blocked.\n");
  std::printf("Medians of %d alternated runs. Updates = ray-voxel incidences.\n\n", repeats);
  std::printf(
      "| set | rays | OctoMap updateNode | umbra | ratio | check |\n|---|---|---|---|---|---|\n");
  for (const std::size_t n : sizes) {
    const auto rays = make_rays(n, 0.3);
    Timing om, ins, u_om1, u_om2, u_no1, u_no2, dda1, dda2;
    for (int rep = 0; rep < repeats; ++rep) {
      om.seconds.push_back(octomap_update_run(rays, om.updates, om.bytes_per_voxel, nullptr));
      ins.seconds.push_back(octomap_insert_ray_run(rays));
      u_om1.seconds.push_back(umbra_run(rays, voxel::UpdateRule::octomap, 1, *cpu, u_om1.updates,
                                        u_om1.bytes_per_voxel, nullptr));
      u_om2.seconds.push_back(umbra_run(rays, voxel::UpdateRule::octomap, 2, *cpu, u_om2.updates,
                                        u_om2.bytes_per_voxel, nullptr));
      u_no1.seconds.push_back(umbra_run(rays, voxel::UpdateRule::noisy_or, 1, *cpu, u_no1.updates,
                                        u_no1.bytes_per_voxel, nullptr));
      u_no2.seconds.push_back(umbra_run(rays, voxel::UpdateRule::noisy_or, 2, *cpu, u_no2.updates,
                                        u_no2.bytes_per_voxel, nullptr));
      dda1.seconds.push_back(parallel_dda_run(rays, 1));
      dda2.seconds.push_back(parallel_dda_run(rays, 2));
    }
    Dump a, b;
    std::uint64_t x;
    double y;
    octomap_update_run(rays, x, y, &a);
    umbra_run(rays, voxel::UpdateRule::octomap, 2, *cpu, x, y, &b);
    const bool same = a == b;
    const double om_rate = om.updates / om.median();
    const auto row = [&](const char* what, const Timing& t, bool octomap_rule) {
      std::printf(
          "| %s | %zu | %.2f M upd/s | %.2f M upd/s, %.2f B/voxel (OctoMap %.1f B/voxel) | %.2fx | "
          "%s |\n",
          what, n, om_rate / 1e6, t.updates / t.median() / 1e6, t.bytes_per_voxel,
          om.bytes_per_voxel, t.updates / t.median() / om_rate,
          !octomap_rule ? "other rule"
          : same        ? "bit-identical to OctoMap"
                        : "DIFFERENT");
    };
    row("octomap rule, 1 thread", u_om1, true);
    row("octomap rule, 2 threads", u_om2, true);
    row("noisy-or, 1 thread", u_no1, false);
    row("noisy-or, 2 threads", u_no2, false);
    std::printf("| OctoMap insertRay (free + end) | %zu | %.2f M upd/s | - | - | timing only |\n",
                n, om.updates / ins.median() / 1e6);
    std::printf(
        "| umbra 2 threads / 1 thread | %zu | - | octomap %.2fx, noisy-or %.2fx | - | - |\n", n,
        u_om1.median() / u_om2.median(), u_no1.median() / u_no2.median());
    const double ceiling = dda1.median() / dda2.median();
    std::printf(
        "| this machine's 2-thread ceiling (DDA alone, nothing shared) | %zu | - | %.2fx; umbra "
        "reaches %.0f %% of it (octomap), %.0f %% (noisy-or) | - | - |\n",
        n, ceiling, 100 * u_om1.median() / u_om2.median() / ceiling,
        100 * u_no1.median() / u_no2.median() / ceiling);
    dda(rays);
  }
  std::printf("\npeak RSS of the whole run: %.0f MiB\n", peak_rss() / 1048576.0);
  return 0;
}

// The CPU footprint crossing kernel with its grid of footprint boxes against testing every
// footprint (the naive version), in the same run, on blocks of 20 x 30 m buildings with 12 m
// streets (the `umbra bench` scene, mapping/crossing_bench) of 160 and 10 000 footprints; paths
// from the streets, 300 m long. Prints the times, the ratio and whether the results are equal.
//   crossing_grid [PATHS]
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include "core/counter_rng.hpp"
#include "kernels/cpu/footprint_rays.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  const std::size_t paths_count = argc > 1 ? std::stoul(argv[1]) : 200000;
  for (const auto& [cols, rows] : {std::pair{16, 10}, std::pair{100, 100}}) {
    std::vector<float> boxes, edges, paths;
    std::vector<std::uint32_t> first{0};
    constexpr float kWidth = 20, kDepth = 30, kStreet = 12;
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const float x0 = c * (kWidth + kStreet), y0 = r * (kDepth + kStreet);
        const float x1 = x0 + kWidth, y1 = y0 + kDepth;
        boxes.insert(boxes.end(), {x0, y0, x1, y1});
        const float v[5][2] = {{x0, y0}, {x0, y1}, {x1, y1}, {x1, y0}, {x0, y0}};
        float along = 0;  // the perimeter position of each edge's start
        for (int e = 0; e < 4; ++e) {
          const float len = std::hypot(v[e + 1][0] - v[e][0], v[e + 1][1] - v[e][1]);
          edges.insert(edges.end(), {v[e][0], v[e][1], v[e + 1][0], v[e + 1][1], along, len});
          along += len;
        }
        first.push_back(static_cast<std::uint32_t>(edges.size() / 6));
      }
    const CounterRng rng(20261217);
    for (std::size_t i = 0; i < paths_count; ++i) {
      const double x = std::floor(rng.uniform(1, i) * cols) * (kWidth + kStreet) - 0.5 * kStreet;
      const double y = rng.uniform(2, i) * rows * (kDepth + kStreet);
      const double az = rng.uniform(3, i) * 2.0 * std::numbers::pi;
      paths.insert(paths.end(),
                   {static_cast<float>(x), static_cast<float>(y), static_cast<float>(std::sin(az)),
                    static_cast<float>(std::cos(az)), 300.0f});
    }
    const std::size_t k = kFootprintRayCapacity;
    struct Out {
      std::vector<std::uint32_t> count, footprint;
      std::vector<float> distance, perimeter;
    };
    auto run = [&](bool grid, Out& o) {
      o = {std::vector<std::uint32_t>(paths_count), std::vector<std::uint32_t>(paths_count * k),
           std::vector<float>(paths_count * k), std::vector<float>(paths_count * k)};
      const auto t0 = std::chrono::steady_clock::now();
      kernels::cpu::cross_footprints({boxes, first, edges}, paths,
                                     {o.count, o.footprint, o.distance, o.perimeter}, grid);
      return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    Out a, b;
    double naive = 1e300, grid = 1e300;
    for (int rep = 0; rep < 3; ++rep) {  // best of 3, alternating
      naive = std::min(naive, run(false, a));
      grid = std::min(grid, run(true, b));
    }
    const bool same =
        a.count == b.count && a.footprint == b.footprint &&
        std::memcmp(a.distance.data(), b.distance.data(), a.distance.size() * 4) == 0 &&
        std::memcmp(a.perimeter.data(), b.perimeter.data(), a.perimeter.size() * 4) == 0;
    fmt::print(
        "{} footprints, {} paths of 300 m: every footprint {:.3f} s, grid {:.3f} s: {:.1f}x; "
        "results {}\n",
        cols * rows, paths_count, naive, grid, naive / grid, same ? "identical" : "DIFFERENT");
  }
}

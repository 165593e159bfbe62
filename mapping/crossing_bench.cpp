#include "mapping/crossing_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/counter_rng.hpp"
#include "core/log.hpp"
#include "kernels/footprint_ray_kernel.hpp"

namespace umbra::mapping {
namespace {

using Clock = std::chrono::steady_clock;
constexpr std::size_t kMaxPaths = 20'000'000;
constexpr int kCols = 16, kRows = 10;
constexpr double kWidth = 20, kDepth = 30, kStreet = 12;

class CrossingBench final : public raster::FamilyBench {
 public:
  explicit CrossingBench(const raster::BenchBudget& budget) : budget_(budget) {
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < kCols; ++c) {
        const float x0 = static_cast<float>(c * (kWidth + kStreet));
        const float y0 = static_cast<float>(r * (kDepth + kStreet));
        const float x1 = x0 + static_cast<float>(kWidth), y1 = y0 + static_cast<float>(kDepth);
        boxes_.insert(boxes_.end(), {x0, y0, x1, y1});
        const float v[5][2] = {{x0, y0}, {x0, y1}, {x1, y1}, {x1, y0}, {x0, y0}};
        float along = 0;
        for (int e = 0; e < 4; ++e) {
          const float len = std::hypot(v[e + 1][0] - v[e][0], v[e + 1][1] - v[e][1]);
          edges_.insert(edges_.end(), {v[e][0], v[e][1], v[e + 1][0], v[e + 1][1], along, len});
          along += len;
        }
        edge_first_.push_back(static_cast<std::uint32_t>(edges_.size() / 6));
      }
    const std::size_t fixed =
        budget.items && *budget.items > 0 ? static_cast<std::size_t>(*budget.items) : 0;
    checked_ = fixed ? std::min(fixed, kMaxPaths) : 50000;
  }
  kernels::KernelFamily family() const override { return kernels::KernelFamily::footprint_rays; }
  std::size_t available() const override { return kMaxPaths; }
  std::size_t checked() const override { return checked_; }

  raster::BenchMeasurement measure(kernels::Backend& backend) override {
    raster::BenchMeasurement m{
        "footprint_rays", backend.name(), backend.device_name(), 0, 0, {}, 0};
    const double probe = run(backend, checked_, &m.checksum);
    std::size_t size = checked_;
    if (!budget_.items) {
      const double per = std::max(probe, 1e-6) / static_cast<double>(checked_);
      size = std::clamp<std::size_t>(
          static_cast<std::size_t>(budget_.seconds / (budget_.warmup + budget_.repeat) / per),
          checked_, kMaxPaths);
    }
    m.items = size;
    for (int r = 0; r < budget_.warmup + budget_.repeat; ++r) {
      const double seconds = run(backend, size, nullptr);
      if (r >= budget_.warmup) m.seconds.push_back(seconds);
      log::info("bench: footprint_rays on {}: {} paths x {} footprints in {:.3f} s", m.backend,
                size, boxes_.size() / 4, seconds);
    }
    m.work = static_cast<double>(size) * static_cast<double>(boxes_.size() / 4);
    return m;
  }

 private:
  void make_paths(std::size_t count) {
    const CounterRng rng(20261216);
    const double street_x = kWidth + kStreet, street_y = kDepth + kStreet;
    while (paths_.size() / 5 < count) {
      const std::size_t i = paths_.size() / 5;
      // On the street west of a random block column, anywhere along it.
      const double x = std::floor(rng.uniform(1, i) * kCols) * street_x - 0.5 * kStreet;
      const double y = rng.uniform(2, i) * kRows * street_y;
      const double az = rng.uniform(3, i) * 2.0 * std::numbers::pi;
      const double el = (5.0 + rng.uniform(4, i) * 85.0) * std::numbers::pi / 180.0;
      paths_.insert(paths_.end(),
                    {static_cast<float>(x), static_cast<float>(y), static_cast<float>(std::sin(az)),
                     static_cast<float>(std::cos(az)), static_cast<float>(300.0 / std::tan(el))});
    }
  }

  double run(kernels::Backend& backend, std::size_t count, std::uint64_t* checksum) {
    make_paths(count);
    constexpr std::size_t K = kFootprintRayCapacity;
    std::vector<std::uint32_t> n(count), f(count * K);
    std::vector<float> d(count * K), p(count * K);
    const kernels::FootprintEdges fe{boxes_, edge_first_, edges_};
    const auto start = Clock::now();
    backend.get<kernels::FootprintRayKernel>().cross(
        fe, std::span<const float>(paths_).first(count * 5), {n, f, d, p});
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (checksum != nullptr) {
      std::uint64_t hash = 1469598103934665603ull;
      for (std::size_t r = 0; r < count; ++r)
        for (std::size_t k = 0; k < std::min<std::size_t>(n[r], K); ++k) {
          std::uint32_t db, pb;
          std::memcpy(&db, &d[r * K + k], 4);
          std::memcpy(&pb, &p[r * K + k], 4);
          for (const std::uint64_t x :
               {std::uint64_t(f[r * K + k]), std::uint64_t(db), std::uint64_t(pb)})
            hash = (hash ^ x) * 1099511628211ull;
        }
      *checksum = hash;
    }
    return seconds;
  }

  raster::BenchBudget budget_;
  std::vector<float> boxes_, edges_, paths_;
  std::vector<std::uint32_t> edge_first_{0};
  std::size_t checked_ = 0;
};

}  // namespace

std::unique_ptr<raster::FamilyBench> make_crossing_bench(const raster::BenchBudget& budget) {
  return std::make_unique<CrossingBench>(budget);
}

}  // namespace umbra::mapping

#include "voxel/voxel_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>

#include "core/counter_rng.hpp"
#include "core/log.hpp"
#include "voxel/accumulate.hpp"

namespace umbra::voxel {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxRays = 10'000'000;

std::vector<VoxelRay> synthetic_rays(std::size_t count, const MapVolume& volume) {
  const CounterRng rng(20261216);
  std::vector<VoxelRay> rays;
  rays.reserve(count);
  const Box3 box = volume.local_bounds();
  for (std::size_t i = 0; i < count; ++i) {
    const std::array<double, 3> p{rng.uniform(1, i) * 200.0, rng.uniform(2, i) * 200.0, 1.5};
    const double az = rng.uniform(3, i) * 2.0 * std::numbers::pi;
    const double el = (10.0 + rng.uniform(4, i) * 80.0) * std::numbers::pi / 180.0;
    const std::array<double, 3> d{std::sin(az) * std::cos(el), std::cos(az) * std::cos(el),
                                  std::sin(el)};
    const auto span = clip_ray(p, d, box);
    VoxelRay r;
    for (int k = 0; k < 3; ++k) {
      r.origin[k] = static_cast<float>(p[k]);
      r.end[k] = static_cast<float>(p[k] + (*span)[1] * d[k]);
    }
    r.log_ratio = rng.uniform(5, i) < 0.3 ? -2.0f : 2.0f;
    rays.push_back(r);
  }
  return rays;
}

class VoxelBench final : public raster::FamilyBench {
 public:
  explicit VoxelBench(const raster::BenchBudget& budget) : budget_(budget) {
    volume_.bounds = {{0, 0, 0}, {200, 200, 100}};
    volume_.resolution = 1.0;
    const std::size_t fixed =
        budget.items && *budget.items > 0 ? static_cast<std::size_t>(*budget.items) : 0;
    checked_ = fixed ? std::min(fixed, kMaxRays) : 20000;
  }
  kernels::KernelFamily family() const override { return kernels::KernelFamily::voxel_rays; }
  std::size_t available() const override { return kMaxRays; }
  std::size_t checked() const override { return checked_; }

  raster::BenchMeasurement measure(kernels::Backend& backend) override {
    raster::BenchMeasurement m{"voxel_rays", backend.name(), backend.device_name(), 0, 0, {}, 0};
    std::uint64_t updates = 0;
    const double probe = run(backend, rays(checked_), &m.checksum, &updates);
    std::size_t size = checked_;
    if (!budget_.items) {
      const double per_ray = std::max(probe, 1e-6) / static_cast<double>(checked_);
      const double fit = budget_.seconds / (budget_.warmup + budget_.repeat) / per_ray;
      size = std::clamp<std::size_t>(static_cast<std::size_t>(fit), checked_, kMaxRays);
    }
    m.items = size;
    const std::span<const VoxelRay> timed = rays(size);
    for (int r = 0; r < budget_.warmup + budget_.repeat; ++r) {
      const double seconds = run(backend, timed, nullptr, &updates);
      if (r >= budget_.warmup) m.seconds.push_back(seconds);
      log::info("bench: voxel_rays on {}: {} rays, {} voxel updates in {:.3f} s", m.backend, size,
                updates, seconds);
    }
    m.work = static_cast<double>(updates);
    return m;
  }

 private:
  std::span<const VoxelRay> rays(std::size_t count) {
    if (rays_.size() < count) rays_ = synthetic_rays(count, volume_);
    return std::span<const VoxelRay>(rays_).first(count);
  }

  double run(kernels::Backend& backend, std::span<const VoxelRay> rays, std::uint64_t* checksum,
             std::uint64_t* updates) {
    VoxelMap map;
    map.volume = volume_;
    UpdateSettings settings;
    settings.passes = 1;
    const auto start = Clock::now();
    const UpdateStats stats = accumulate_rays(
        map, rays, settings, backend.get<kernels::VoxelRayKernel>(), nullptr, nullptr);
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    *updates = stats.voxel_updates;
    if (checksum != nullptr) {
      std::uint64_t hash = 1469598103934665603ull;
      map.bricks.for_each([&](const VoxelKey& k, float v) {
        std::uint32_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        for (const std::uint64_t x :
             {std::uint64_t(std::uint32_t(k.x)), std::uint64_t(std::uint32_t(k.y)),
              std::uint64_t(std::uint32_t(k.z)), std::uint64_t(bits)})
          hash = (hash ^ x) * 1099511628211ull;
      });
      *checksum = hash;
    }
    return seconds;
  }

  raster::BenchBudget budget_;
  MapVolume volume_;
  std::size_t checked_ = 0;
  std::vector<VoxelRay> rays_;
};

}  // namespace

std::unique_ptr<raster::FamilyBench> make_voxel_bench(const raster::BenchBudget& budget) {
  return std::make_unique<VoxelBench>(budget);
}

}  // namespace umbra::voxel

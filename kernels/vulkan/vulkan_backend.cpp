#include "kernels/vulkan/vulkan_backend.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"
#include "kernels/max_pyramid.hpp"
#include "kernels/sem_common.h"
#include "kernels/sem_elevation.hpp"
#include "kernels/sem_rays.hpp"
#include "kernels/sem_request.hpp"
#include "kernels/vulkan/fallback_rule.hpp"
#include "kernels/vulkan/footprint_rays_vulkan.hpp"
#include "kernels/vulkan/gpu.hpp"
#include "kernels/vulkan/sem_gpu_layout.h"
#include "kernels/vulkan/voxel_rays_vulkan.hpp"
#include "sem_march_spirv.hpp"

namespace umbra::kernels {
namespace {

constexpr std::uint32_t kWorkgroup = 64;
constexpr std::uint32_t kBindings = 8;
// A batch's target and output buffers stay below this, so that transfers stream through the
// staging buffer in a few chunks and the rest of the budget is left for the grid.
constexpr std::uint64_t kMaxBatchBytes = 256ull << 20;

class VulkanSemKernel;

class VulkanPlan final : public SemPlan {
 public:
  VulkanPlan(VulkanSemKernel& kernel, std::shared_ptr<gpu::Device> device, const HeightGrid& grid,
             const SemSettings& settings);
  void run(std::span<const CellIndex> targets, const SemOutput& output) const;

 private:
  void upload_grid();
  void upload_rays();
  void upload_pyramid();
  void ensure_batch(std::size_t count, bool extras) const;
  std::size_t batch_limit(bool extras) const;

  VulkanSemKernel& kernel_;
  std::shared_ptr<gpu::Device> device_;  // first: destroyed after the buffers
  RayTable rays_;
  std::uint32_t ray_stride_ = 1;
  int pyramid_levels_ = 0;
  float global_max_ = -std::numeric_limits<float>::infinity();
  gpu::Buffer heights_, checkpoints_, ray_lengths_, pyramid_, levels_;
  // Per-batch buffers, grown when a larger batch arrives and reused otherwise.
  mutable gpu::Buffer targets_, tangents_, extras_;
  mutable gpu::Bindings bindings_;
  mutable std::size_t capacity_ = 0;
  mutable bool bound_extras_ = false;
  mutable std::vector<float> tangent_scratch_;
  mutable std::vector<std::uint32_t> extras_scratch_;
};

class VulkanSemKernel final : public SemKernel {
 public:
  VulkanSemKernel(std::shared_ptr<gpu::Device> device, gpu::FallbackRule& fallback)
      : device_(std::move(device)), fallback_(fallback) {}

  std::unique_ptr<SemPlan> prepare(const HeightGrid& grid, const SemSettings& settings) override {
    settings.validate();
    const auto on_cpu = [&](Backend& cpu) { return cpu.get<SemKernel>().prepare(grid, settings); };
    if (!fallback_.fallen_back() && settings.method == SemMethod::sweep) {
      if (!fallback_.has_fallback())
        fail(
            "--method sweep runs on the cpu backend only; use --method pyramid (the same "
            "values as naive, faster) with --backend vulkan, or --backend cpu");
      fallback_.give_up("--method sweep runs on the cpu backend only");
    }
    return fallback_.run(
        [&]() -> std::unique_ptr<SemPlan> {
          return std::make_unique<VulkanPlan>(*this, device_, grid, settings);
        },
        on_cpu);
  }

  // A GPU wants millions of invocations per dispatch: 2^25 target-azimuths (128 MiB of masks).
  std::size_t preferred_batch_targets(int azimuths) const override {
    if (fallback_.fallen_back())
      return fallback_.fallback().get<SemKernel>().preferred_batch_targets(azimuths);
    return std::clamp<std::size_t>((std::size_t{1} << 25) / static_cast<std::size_t>(azimuths),
                                   8192, std::size_t{1} << 20);
  }

  using SemKernel::run;
  void run(const SemPlan& plan, std::span<const CellIndex> targets,
           const SemOutput& output) override {
    const auto* gpu_plan = dynamic_cast<const VulkanPlan*>(&plan);
    if (gpu_plan == nullptr)  // a plan the fallback prepared
      return fallback_.fallback().get<SemKernel>().run(plan, targets, output);
    fallback_.run([&] { gpu_plan->run(targets, output); },
                  [&](Backend& cpu) {
                    cpu.get<SemKernel>().run(plan.grid(), targets, plan.settings(), output);
                  });
  }

  // Pipelines are compiled once per azimuth count and variant, then shared by every plan.
  const gpu::Pipeline& pipeline(int azimuths, bool extras) {
    const auto key = std::make_pair(azimuths, extras);
    auto it = pipelines_.find(key);
    if (it == pipelines_.end()) {
      const gpu::SpecConstant constants[] = {
          {UMBRA_SEM_SPEC_WORKGROUP, kWorkgroup},
          {UMBRA_SEM_SPEC_AZIMUTHS, static_cast<std::uint32_t>(azimuths)},
          {UMBRA_SEM_SPEC_EXTRAS, extras ? 1u : 0u}};
      it = pipelines_
               .emplace(key, device_->create_pipeline(gpu::sem_march_spirv(), kBindings,
                                                      sizeof(SemParams), constants))
               .first;
    }
    return it->second;
  }

 private:
  std::shared_ptr<gpu::Device> device_;
  gpu::FallbackRule& fallback_;
  std::map<std::pair<int, bool>, gpu::Pipeline> pipelines_;
};

// The device, the fallback rule and one implementation per family the GPU has; a family it
// lacks is served by the fallback (saying so once) or is missing.
class VulkanBackend final : public Backend {
 public:
  VulkanBackend(std::shared_ptr<gpu::Device> device, std::unique_ptr<Backend> fallback)
      : device_(std::move(device)),
        fallback_(std::move(fallback)),
        sem_(device_, fallback_),
        voxel_rays_(make_vulkan_voxel_ray_kernel(device_, fallback_)),
        footprint_rays_(make_vulkan_footprint_ray_kernel(device_, fallback_)) {}

  std::string name() const override {
    return fallback_.fallen_back() ? fallback_.fallback().name() : "vulkan";
  }
  std::string device_name() const override {
    const gpu::DeviceInfo& info = device_->info();
    return fmt::format("{} [{}, #{}]", info.name, info.type, info.index);
  }

 protected:
  // A family without a GPU implementation goes to the fallback, said once per family.
  void* implementation(KernelFamily family) override {
    if (void* gpu = implementation_among(family, sem_, *voxel_rays_, *footprint_rays_)) return gpu;
    if (!fallback_.has_fallback()) return nullptr;
    if (handed_over_.insert(family).second)
      log::info("{} kernel: no vulkan implementation; it runs on {}", family_name(family),
                fallback_.fallback().name());
    return implementation_in(fallback_.fallback(), family);
  }

 private:
  std::shared_ptr<gpu::Device> device_;
  gpu::FallbackRule fallback_;
  VulkanSemKernel sem_;
  std::unique_ptr<VoxelRayKernel> voxel_rays_;
  std::unique_ptr<FootprintRayKernel> footprint_rays_;
  std::set<KernelFamily> handed_over_;
};

VulkanPlan::VulkanPlan(VulkanSemKernel& kernel, std::shared_ptr<gpu::Device> device,
                       const HeightGrid& grid, const SemSettings& settings)
    : SemPlan(grid, settings), kernel_(kernel), device_(std::move(device)), rays_(settings, grid) {
  const std::uint64_t cells = static_cast<std::uint64_t>(grid.heights.cell_count());
  if (cells >= (1ull << 32) || grid.heights.width >= (1ll << 31) ||
      grid.heights.height >= (1ll << 31))
    throw gpu::Unavailable(fmt::format(
        "Vulkan: a {}x{} grid is too large for 32-bit indexing on the GPU (use --max-distance "
        "for tiles)",
        grid.heights.width, grid.heights.height));
  upload_grid();
  upload_rays();
  // The CPU backend's rule (SemSettings::pyramid_min_ray); the values are the same either way.
  if (settings.method == SemMethod::pyramid && rays_.longest() >= settings.pyramid_min_ray)
    upload_pyramid();
  else {  // bound but never read
    pyramid_ = device_->create_buffer(sizeof(float), "max pyramid");
    levels_ = device_->create_buffer(sizeof(SemPyramidLevel), "max pyramid levels");
  }
}

void VulkanPlan::upload_grid() {
  const GridView<const float>& h = grid().heights;
  const std::uint64_t bytes = static_cast<std::uint64_t>(h.cell_count()) * sizeof(float);
  heights_ = device_->create_buffer(bytes, "DSM heights");
  // Nodata goes up as -infinity: it never raises a mask, and the GPU need not honour NaN.
  device_->upload(heights_, 0, bytes,
                  [&](std::byte* staging, std::uint64_t first, std::uint64_t n) {
                    const std::int64_t begin = static_cast<std::int64_t>(first / sizeof(float));
                    const std::int64_t count = static_cast<std::int64_t>(n / sizeof(float));
                    float* out = reinterpret_cast<float*>(staging);
                    for (std::int64_t i = 0; i < count; ++i) {
                      const std::int64_t cell = begin + i;
                      const float v = h(cell / h.width, cell % h.width);
                      out[i] = std::isnan(v) ? -std::numeric_limits<float>::infinity() : v;
                    }
                  });
}

void VulkanPlan::upload_rays() {
  const int azimuths = rays_.azimuth_count();
  ray_stride_ = static_cast<std::uint32_t>(rays_.longest()) + 1;
  std::vector<SemCheckpoint> table(static_cast<std::size_t>(azimuths) * ray_stride_,
                                   SemCheckpoint{0, 0, 0.0f});
  std::vector<std::int32_t> lengths(static_cast<std::size_t>(azimuths));
  for (int a = 0; a < azimuths; ++a) {
    lengths[a] = rays_.length(a);
    SemCheckpoint* row = &table[static_cast<std::size_t>(a) * ray_stride_];
    for (int k = 0; k <= rays_.length(a); ++k)
      row[k] = {rays_.d_row(a)[k], rays_.d_col(a)[k], rays_.inverse_distance(a)[k]};
  }
  checkpoints_ = device_->create_buffer(table.size() * sizeof(SemCheckpoint), "ray checkpoints");
  device_->upload(checkpoints_, table.data(), table.size() * sizeof(SemCheckpoint));
  ray_lengths_ = device_->create_buffer(lengths.size() * sizeof(std::int32_t), "ray lengths");
  device_->upload(ray_lengths_, lengths.data(), lengths.size() * sizeof(std::int32_t));
}

void VulkanPlan::upload_pyramid() {
  const MaxPyramid pyramid(grid().heights);
  pyramid_levels_ = pyramid.top_level();
  global_max_ = pyramid.global_max();
  std::vector<SemPyramidLevel> levels;
  std::vector<float> values;
  for (int level = 1; level <= pyramid_levels_; ++level) {
    levels.push_back({static_cast<std::uint32_t>(values.size()),
                      static_cast<std::int32_t>(pyramid.level_width(level)),
                      static_cast<std::int32_t>(pyramid.level_height(level))});
    const std::vector<float>& m = pyramid.level_max(level);
    values.insert(values.end(), m.begin(), m.end());
  }
  pyramid_ = device_->create_buffer(values.size() * sizeof(float), "max pyramid");
  device_->upload(pyramid_, values.data(), values.size() * sizeof(float));
  levels_ = device_->create_buffer(levels.size() * sizeof(SemPyramidLevel), "max pyramid levels");
  device_->upload(levels_, levels.data(), levels.size() * sizeof(SemPyramidLevel));
}

std::size_t VulkanPlan::batch_limit(bool extras) const {
  const std::uint64_t azimuths = static_cast<std::uint64_t>(settings().azimuth_count());
  const std::uint64_t per_target =
      sizeof(SemTarget) + azimuths * sizeof(float) + (extras ? azimuths * 8 : 0);
  const std::uint64_t in_use =
      device_->allocated_bytes() - targets_.bytes() - tangents_.bytes() - extras_.bytes();
  const std::uint64_t free =
      device_->budget_bytes() > in_use ? device_->budget_bytes() - in_use : 0;
  // Less a little for the small buffers allocated beside the batch (the 4-byte extras buffer
  // bound when the extras are off).
  const std::uint64_t slack = 1ull << 16;
  const std::uint64_t bytes =
      std::min<std::uint64_t>(free > slack ? free - slack : 0, kMaxBatchBytes);
  const std::uint64_t by_groups =
      static_cast<std::uint64_t>(device_->info().max_workgroup_count_x) * kWorkgroup;
  // No buffer beyond what one binding can address (128 MiB on lavapipe).
  const std::uint64_t range = device_->info().max_storage_buffer_range;
  const std::uint64_t by_range =
      std::min(range / (azimuths * (extras ? 8 : sizeof(float))), range / sizeof(SemTarget));
  std::uint64_t limit = std::min({bytes / per_target, by_groups, by_range});
  if (limit < kWorkgroup)
    throw gpu::Unavailable(fmt::format(
        "Vulkan: {:.1f} MiB of the --gpu-memory budget are left after the grid, too little for "
        "one batch of {} targets",
        free / 1048576.0, kWorkgroup));
  return static_cast<std::size_t>(limit);
}

void VulkanPlan::ensure_batch(std::size_t count, bool extras) const {
  if (count <= capacity_ && (bound_extras_ || !extras) && capacity_ > 0) return;
  const std::uint64_t azimuths = static_cast<std::uint64_t>(settings().azimuth_count());
  targets_ = {};  // release first, so the budget holds only one generation
  tangents_ = {};
  extras_ = {};
  capacity_ = std::max(count, capacity_);
  targets_ = device_->create_buffer(capacity_ * sizeof(SemTarget), "SEM targets");
  tangents_ = device_->create_buffer(capacity_ * azimuths * sizeof(float), "SEM masks");
  extras_ = device_->create_buffer(extras ? capacity_ * azimuths * 8 : 4, "SEM extras");
  bound_extras_ = extras;
  const gpu::Buffer* buffers[kBindings] = {&heights_, &checkpoints_, &ray_lengths_, &targets_,
                                           &pyramid_, &levels_,      &tangents_,    &extras_};
  bindings_ =
      device_->create_bindings(kernel_.pipeline(static_cast<int>(azimuths), extras), buffers);
}

void VulkanPlan::run(std::span<const CellIndex> targets, const SemOutput& output) const {
  const HeightGrid& g = grid();
  const SemSettings& s = settings();
  check_sem_request(g, s, targets, output);
  const bool extras = !output.nodata_cells.empty() || !output.horizon_distance_m.empty();
  const std::size_t azimuths = static_cast<std::size_t>(s.azimuth_count());
  const gpu::Pipeline& pipeline = kernel_.pipeline(static_cast<int>(azimuths), extras);
  const std::size_t limit = batch_limit(extras);

  for (std::size_t first = 0; first < targets.size(); first += limit) {
    const std::size_t count = std::min(limit, targets.size() - first);
    const std::span<const CellIndex> batch = targets.subspan(first, count);
    ensure_batch(count, extras);
    device_->upload(
        targets_, 0, count * sizeof(SemTarget),
        [&](std::byte* staging, std::uint64_t byte0, std::uint64_t n) {
          const std::size_t t0 = byte0 / sizeof(SemTarget);
          SemTarget* out = reinterpret_cast<SemTarget*>(staging);
          for (std::size_t i = 0; i < n / sizeof(SemTarget); ++i) {
            const CellIndex c = batch[t0 + i];
            const float ground = g.heights(c.row, c.col);
            out[i] = {static_cast<std::int32_t>(c.row), static_cast<std::int32_t>(c.col),
                      std::isnan(ground) ? std::numeric_limits<float>::infinity()
                                         : umbra_observer_height(ground, s.observer_height_m)};
          }
        });
    SemParams params{static_cast<std::uint32_t>(count),
                     0,
                     ray_stride_,
                     static_cast<std::int32_t>(g.heights.width),
                     static_cast<std::int32_t>(g.heights.height),
                     pyramid_levels_,
                     global_max_};
    const std::uint32_t groups_x =
        static_cast<std::uint32_t>((count + kWorkgroup - 1) / kWorkgroup);
    const std::uint32_t max_y = device_->info().max_workgroup_count_y;
    for (std::size_t a0 = 0; a0 < azimuths; a0 += max_y) {
      params.first_azimuth = static_cast<std::uint32_t>(a0);
      const auto rows = static_cast<std::uint32_t>(std::min<std::size_t>(max_y, azimuths - a0));
      device_->dispatch(pipeline, bindings_, &params, sizeof(params), groups_x, rows);
    }

    const std::size_t n = count * azimuths;
    tangent_scratch_.resize(std::max(tangent_scratch_.size(), n));
    device_->download(tangents_, 0, n * sizeof(float),
                      [&](const std::byte* staging, std::uint64_t byte0, std::uint64_t bytes) {
                        std::memcpy(reinterpret_cast<std::byte*>(tangent_scratch_.data()) + byte0,
                                    staging, bytes);
                      });
    if (extras) {
      extras_scratch_.resize(std::max(extras_scratch_.size(), 2 * n));
      device_->download(extras_, 0, n * 8,
                        [&](const std::byte* staging, std::uint64_t byte0, std::uint64_t bytes) {
                          std::memcpy(reinterpret_cast<std::byte*>(extras_scratch_.data()) + byte0,
                                      staging, bytes);
                        });
    }
    // Azimuth-major on the device, target-major for the caller.
    tbb::parallel_for(std::size_t{0}, count, [&](std::size_t t) {
      const CellIndex target = batch[t];
      const bool nodata = std::isnan(g.heights(target.row, target.col));
      for (std::size_t a = 0; a < azimuths; ++a) {
        const std::size_t device_index = a * count + t;
        const std::size_t o = (first + t) * azimuths + a;
        output.elevation_deg[o] = nodata
                                      ? std::numeric_limits<float>::quiet_NaN()
                                      : elevation_deg_from_tangent(tangent_scratch_[device_index]);
        const int ai = static_cast<int>(a);
        if (!output.edge_reached.empty())
          output.edge_reached[o] = rays_.first_outside(ai, target) <= rays_.length(ai) ? 1 : 0;
        if (!output.nodata_cells.empty())
          output.nodata_cells[o] = extras_scratch_[2 * device_index + 1];
        if (!output.horizon_distance_m.empty()) {
          const std::uint32_t k = nodata ? 0 : extras_scratch_[2 * device_index];
          output.horizon_distance_m[o] =
              k > 0 ? static_cast<float>(1.0 / rays_.inverse_distance(ai)[k])
                    : std::numeric_limits<float>::quiet_NaN();
        }
      }
    });
  }
}

}  // namespace

std::unique_ptr<Backend> make_vulkan_backend(const BackendOptions& options,
                                             std::unique_ptr<Backend> fallback) {
  return std::make_unique<VulkanBackend>(gpu::Device::open(options.device, options.gpu_memory),
                                         std::move(fallback));
}

std::unique_ptr<Backend> make_auto_backend(const BackendOptions& options) {
  std::vector<gpu::DeviceInfo> devices;
  try {
    devices = gpu::list_devices();
  } catch (const gpu::Unavailable& e) {
    log::info("--backend auto: {}; using cpu", e.what());
    return make_cpu_backend();
  }
  if (options.device >= static_cast<int>(devices.size()))
    fail("--device {}: this machine has {} Vulkan device(s) (see `umbra devices`)", options.device,
         devices.size());
  const int index = options.device >= 0 ? options.device : gpu::preferred_device(devices);
  if (index < 0) {
    log::info("--backend auto: no Vulkan device; using cpu");
    return make_cpu_backend();
  }
  if (options.device < 0 && devices[static_cast<std::size_t>(index)].is_cpu()) {
    log::info(
        "--backend auto: the only Vulkan device is {}, a CPU device slower than the cpu "
        "backend; using cpu (--backend vulkan runs it anyway)",
        devices[static_cast<std::size_t>(index)].name);
    return make_cpu_backend();
  }
  try {
    BackendOptions chosen = options;
    chosen.device = index;
    auto backend = make_vulkan_backend(chosen, make_cpu_backend());
    log::info("--backend auto: using vulkan on {}", backend->device_name());
    return backend;
  } catch (const gpu::Unavailable& e) {
    log::warn("{}; falling back to the cpu backend", e.what());
    return make_cpu_backend();
  }
}

}  // namespace umbra::kernels

#include "raster/kernel_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <span>

#include "core/elapsed.hpp"
#include "core/log.hpp"

namespace umbra::raster {
namespace {

// Every target cell in one order, whole rows spread over the grid (van der Corput order of the
// rows), so that the first N serve any size and every backend's first N are the same cells.
std::vector<CellIndex> ordered_targets(std::int64_t width, std::int64_t height) {
  std::vector<std::int64_t> rows;
  std::vector<bool> taken(static_cast<std::size_t>(height), false);
  for (std::uint32_t i = 0; static_cast<std::int64_t>(rows.size()) < height; ++i) {
    double v = 0, base = 0.5;
    for (std::uint32_t k = i; k != 0; k >>= 1, base *= 0.5)
      if (k & 1) v += base;
    const auto row =
        std::min(height - 1, static_cast<std::int64_t>(v * static_cast<double>(height)));
    if (taken[static_cast<std::size_t>(row)]) continue;
    taken[static_cast<std::size_t>(row)] = true;
    rows.push_back(row);
  }
  std::vector<CellIndex> targets;
  targets.reserve(static_cast<std::size_t>(width * height));
  for (const std::int64_t row : rows)
    for (std::int64_t c = 0; c < width; ++c) targets.push_back({row, c});
  return targets;
}

// One run over targets [0, count): seconds, and the checksum of the first `checked` targets.
double time_run(kernels::Backend& backend, const kernels::HeightGrid& grid,
                std::span<const CellIndex> targets, const kernels::SemSettings& settings,
                std::size_t checked, std::uint64_t* checksum) {
  const std::size_t azimuths = static_cast<std::size_t>(settings.azimuth_count());
  kernels::SemKernel& sem = backend.get<kernels::SemKernel>();
  const std::size_t batch = (sem.preferred_batch_targets(settings.azimuth_count()) + 7) / 8 * 8;
  std::vector<float> masks(std::min(batch, targets.size()) * azimuths);
  std::uint64_t hash = 14695981039346656037ull;
  double hashing = 0.0;
  const auto start = std::chrono::steady_clock::now();
  const auto plan = sem.prepare(grid, settings);
  for (std::size_t first = 0; first < targets.size(); first += batch) {
    const std::size_t count = std::min(batch, targets.size() - first);
    const std::span<float> out(masks.data(), count * azimuths);
    sem.run(*plan, targets.subspan(first, count), {out, {}, {}, {}});
    if (checksum != nullptr && first < checked) {
      const auto hash_start = std::chrono::steady_clock::now();
      for (const float v : out.first(std::min(count, checked - first) * azimuths)) {
        std::uint32_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        hash = (hash ^ bits) * 1099511628211ull;
      }
      hashing += seconds_since(hash_start);
    }
  }
  if (checksum != nullptr) *checksum = hash;
  return seconds_since(start) - hashing;
}

// A probe run on the first `checked` targets (it also gives the parity checksum), then, unless
// the size is fixed, as many targets as the budget allows for the warm-up and timed runs.
BenchMeasurement measure(kernels::Backend& backend, const kernels::HeightGrid& grid,
                         std::span<const CellIndex> all, const kernels::SemSettings& settings,
                         std::size_t checked, const BenchBudget& o) {
  BenchMeasurement m{"sem", backend.name(), backend.device_name(), 0, 0, {}, 0};
  const double probe = time_run(backend, grid, all.first(checked), settings, checked, &m.checksum);
  std::size_t size = all.size();
  if (!o.items) {
    const double per_target = std::max(probe, 1e-6) / static_cast<double>(checked);
    const double fit = o.seconds / (o.warmup + o.repeat) / per_target;
    size = std::clamp<std::size_t>(static_cast<std::size_t>(fit), checked, all.size());
  }
  m.items = size;
  m.work = static_cast<double>(size) * settings.azimuth_count();
  log::info("bench: {} on {}: probe of {} targets in {:.3f} s; timing {} targets", m.family,
            m.backend, checked, probe, size);
  for (int run = 0; run < o.warmup + o.repeat; ++run) {
    const double seconds = time_run(backend, grid, all.first(size), settings, 0, nullptr);
    if (run >= o.warmup) m.seconds.push_back(seconds);
    log::info("bench: {} on {}: {} {}/{}: {:.3f} s", m.family, m.backend,
              run < o.warmup ? "warm-up" : "run", run < o.warmup ? run + 1 : run - o.warmup + 1,
              run < o.warmup ? o.warmup : o.repeat, seconds);
  }
  return m;
}

class SemBench final : public FamilyBench {
 public:
  SemBench(const Raster<float>& dsm, const kernels::SemSettings& settings,
           const BenchBudget& budget)
      : grid_{dsm.view(), dsm.georef.transform.cell_width_m, dsm.georef.transform.cell_height_m},
        settings_(settings),
        budget_(budget),
        targets_(ordered_targets(dsm.width(), dsm.height())) {
    available_ = targets_.size();
    if (budget.items && *budget.items > 0 &&
        static_cast<std::size_t>(*budget.items) < targets_.size())
      targets_.resize(static_cast<std::size_t>(*budget.items));
    // All of a fixed size, else a probe of four rows: the same first cells on every backend.
    checked_ = budget.items ? targets_.size()
                            : std::min<std::size_t>(targets_.size(),
                                                    static_cast<std::size_t>(dsm.width()) * 4);
  }
  kernels::KernelFamily family() const override { return kernels::KernelFamily::sem; }
  std::size_t available() const override { return available_; }
  std::size_t checked() const override { return checked_; }
  std::optional<std::string> skip_reason(kernels::Backend& backend) const override {
    if (auto why = FamilyBench::skip_reason(backend)) return why;
    if (settings_.method == kernels::SemMethod::sweep && backend.name() != "cpu")
      return "--method sweep runs on the cpu backend only";
    return std::nullopt;
  }
  BenchMeasurement measure(kernels::Backend& backend) override {
    return raster::measure(backend, grid_, targets_, settings_, checked_, budget_);
  }

 private:
  kernels::HeightGrid grid_;
  kernels::SemSettings settings_;
  BenchBudget budget_;
  std::vector<CellIndex> targets_;
  std::size_t available_ = 0, checked_ = 0;
};

}  // namespace

std::optional<std::string> FamilyBench::skip_reason(kernels::Backend& backend) const {
  if (!backend.has(family()))
    return std::string("no ") + std::string(kernels::family_name(family())) + " kernel";
  return std::nullopt;
}

std::unique_ptr<FamilyBench> make_sem_bench(const Raster<float>& dsm,
                                            const kernels::SemSettings& settings,
                                            const BenchBudget& budget) {
  return std::make_unique<SemBench>(dsm, settings, budget);
}

}  // namespace umbra::raster

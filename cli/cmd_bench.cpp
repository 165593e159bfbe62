// umbra bench: every kernel on every backend that runs here, on a DSM or a synthetic city, timed
// after a warm-up, with the outputs checksummed so the table also shows parity.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "raster/gdal_io.hpp"
#include "raster/synthetic_city.hpp"

namespace umbra::cli {
namespace {

struct BenchOptions {
  std::string dsm;  // empty: synthetic city
  std::int64_t size = 1000;
  double cell_size = 1.0;
  std::uint64_t seed = 1;
  std::vector<std::string> backends;  // empty: every backend that runs here
  std::vector<std::string> kernels = {"sem"};
  SemFlags sem;
  std::optional<std::int64_t> targets;  // fixed size (0: every cell); none: sized by --seconds
  double seconds = 10.0;                // time budget per kernel and backend
  int repeat = 3;
  int warmup = 1;
  bool json = false;
};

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

struct Measurement {
  std::string kernel, backend, device;
  std::size_t targets = 0;      // the size timed (reached within the budget, or fixed)
  std::vector<double> seconds;  // timed runs
  std::uint64_t checksum = 0;   // FNV-1a of the masks' bits of the first `checked` targets
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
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
Measurement measure(kernels::Backend& backend, const kernels::HeightGrid& grid,
                    std::span<const CellIndex> all, const kernels::SemSettings& settings,
                    std::size_t checked, const BenchOptions& o) {
  Measurement m{"sem", backend.name(), backend.device_name(), 0, {}, 0};
  const double probe = time_run(backend, grid, all.first(checked), settings, checked, &m.checksum);
  std::size_t size = all.size();
  if (!o.targets) {
    const double per_target = std::max(probe, 1e-6) / static_cast<double>(checked);
    const double fit = o.seconds / (o.warmup + o.repeat) / per_target;
    size = std::clamp<std::size_t>(static_cast<std::size_t>(fit), checked, all.size());
  }
  m.targets = size;
  log::info("bench: {} on {}: probe of {} targets in {:.3f} s; timing {} targets", m.kernel,
            m.backend, checked, probe, size);
  for (int run = 0; run < o.warmup + o.repeat; ++run) {
    const double seconds = time_run(backend, grid, all.first(size), settings, 0, nullptr);
    if (run >= o.warmup) m.seconds.push_back(seconds);
    log::info("bench: {} on {}: {} {}/{}: {:.3f} s", m.kernel, m.backend,
              run < o.warmup ? "warm-up" : "run", run < o.warmup ? run + 1 : run - o.warmup + 1,
              run < o.warmup ? o.warmup : o.repeat, seconds);
  }
  return m;
}

std::vector<std::unique_ptr<kernels::Backend>> open_backends(const BenchOptions& o,
                                                             const GlobalOptions& global) {
  std::vector<std::string> names = o.backends;
  const bool all = names.empty();
  if (all) names = {"cpu", "vulkan"};
  std::vector<std::unique_ptr<kernels::Backend>> backends;
  for (const std::string& name : names) {
    GlobalOptions g = global;
    g.backend = name;
    try {
      backends.push_back(make_backend(g));
    } catch (const Error& e) {
      if (!all) throw;  // a backend asked for by name must run
      log::warn("bench: skipping {}: {}", name, e.what());
    }
  }
  return backends;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void run_bench(const BenchOptions& o, const GlobalOptions& global) {
  if (o.repeat < 1 || o.repeat > 1000 || o.warmup < 0 || o.warmup > 100)
    fail("bench: --repeat must be 1..1000 and --warmup 0..100");
  for (const std::string& k : o.kernels)
    if (k != "sem") fail("bench: --kernel '{}' is unknown (kernels so far: sem)", k);
  const kernels::SemSettings settings = o.sem.settings();

  raster::Raster<float> dsm;
  std::string input;
  if (o.dsm.empty()) {
    if (o.size < 16 || o.size > 100000)
      fail("bench: --size {} is out of range (16..100000)", o.size);
    dsm = raster::synthetic_city({o.size, o.size, o.cell_size, o.seed, 0.0});
    input =
        fmt::format("synthetic city {}x{} at {:g} m, seed {}", o.size, o.size, o.cell_size, o.seed);
  } else {
    const auto source = raster::RasterSource::open(o.dsm, raster::GridCheck::metric_north_up);
    source.min_max();  // refuses a DSM with no valid cell
    dsm = source.read_all();
    input = fmt::format("{} ({}x{} at {:g} m)", o.dsm, dsm.width(), dsm.height(),
                        dsm.georef.transform.cell_width_m);
  }
  const kernels::HeightGrid grid{dsm.view(), dsm.georef.transform.cell_width_m,
                                 dsm.georef.transform.cell_height_m};
  std::vector<CellIndex> targets = ordered_targets(dsm.width(), dsm.height());
  if (o.targets && *o.targets > 0 && static_cast<std::size_t>(*o.targets) < targets.size())
    targets.resize(static_cast<std::size_t>(*o.targets));
  // The parity checksum covers the same first cells on every backend: all of them when the size
  // is fixed, else a probe of a few rows.
  const std::size_t checked =
      o.targets ? targets.size()
                : std::min<std::size_t>(targets.size(), static_cast<std::size_t>(dsm.width()) * 4);
  log::info("bench: {}, {} azimuths, method {}, {}", input, settings.azimuth_count(), o.sem.method,
            o.targets ? fmt::format("{} targets", targets.size())
                      : fmt::format("targets sized to --seconds {:g} per backend", o.seconds));

  auto backends = open_backends(o, global);
  std::vector<Measurement> results;
  for (auto& backend : backends) {
    if (settings.method == kernels::SemMethod::sweep && backend->name() != "cpu") {
      log::warn("bench: skipping {}: --method sweep runs on the cpu backend only", backend->name());
      continue;
    }
    results.push_back(measure(*backend, grid, targets, settings, checked, o));
  }

  std::optional<double> cpu_median;
  double cpu_rate = 0;  // cell-azimuths per second
  std::optional<std::uint64_t> cpu_checksum;
  for (const Measurement& m : results)
    if (m.backend == "cpu" && !cpu_median) {
      cpu_median = median(m.seconds);
      cpu_rate = static_cast<double>(m.targets) * settings.azimuth_count() / *cpu_median;
      cpu_checksum = m.checksum;
    }
  nlohmann::json doc;
  doc["input"] = {
      {"description", input},
      {"width", dsm.width()},
      {"height", dsm.height()},
      {"targets", o.targets ? nlohmann::json(targets.size()) : nlohmann::json(nullptr)},
      {"available_targets", dsm.width() * dsm.height()},
      {"checked_targets", checked},
      {"azimuths", settings.azimuth_count()},
      {"method", o.sem.method},
      {"max_distance_m", std::isfinite(o.sem.max_distance) ? nlohmann::json(o.sem.max_distance)
                                                           : nlohmann::json(nullptr)}};
  doc["seconds_budget"] = o.targets ? nlohmann::json(nullptr) : nlohmann::json(o.seconds);
  doc["repeat"] = o.repeat;
  doc["warmup"] = o.warmup;
  doc["results"] = nlohmann::json::array();
  for (const Measurement& m : results) {
    const double med = median(m.seconds);
    const double cell_azimuths =
        static_cast<double>(m.targets) * static_cast<double>(settings.azimuth_count());
    nlohmann::json r = {
        {"targets", m.targets},
        {"cell_azimuths", cell_azimuths},
        {"kernel", m.kernel},
        {"backend", m.backend},
        {"device", m.device},
        {"seconds",
         {{"min", *std::min_element(m.seconds.begin(), m.seconds.end())},
          {"median", med},
          {"max", *std::max_element(m.seconds.begin(), m.seconds.end())}}},
        {"cell_azimuths_per_second", cell_azimuths / med},
        {"checksum", fmt::format("{:016x}", m.checksum)},
    };
    // Throughput against throughput: the backends may have timed different sizes.
    r["speedup_vs_cpu"] =
        cpu_median ? nlohmann::json(cell_azimuths / med / cpu_rate) : nlohmann::json(nullptr);
    r["same_as_cpu"] =
        cpu_checksum ? nlohmann::json(m.checksum == *cpu_checksum) : nlohmann::json(nullptr);
    doc["results"].push_back(r);
  }
  if (o.json) {
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::cout << fmt::format(
      "input: {}\n{} azimuths, method {}; {} timed runs after {} warm-up; {}; parity over the "
      "first {} targets\n\n",
      input, settings.azimuth_count(), o.sem.method, o.repeat, o.warmup,
      o.targets ? fmt::format("{} targets", targets.size())
                : fmt::format("targets sized to about {:g} s per backend (--seconds)", o.seconds),
      checked);
  std::cout << fmt::format("{:<6} {:<7} {:<40} {:>9} {:>8} {:>8} {:>8} {:>11} {:>8} {:>6}\n",
                           "kernel", "backend", "device", "targets", "min s", "median s", "max s",
                           "cell-az/s", "vs cpu", "parity");
  for (const auto& r : doc["results"]) {
    std::string device = r["device"].get<std::string>();
    if (device.size() > 40) device = device.substr(0, 37) + "...";
    const auto& sec = r["seconds"];
    std::cout << fmt::format(
        "{:<6} {:<7} {:<40} {:>9} {:>8.3f} {:>8.3f} {:>8.3f} {:>11.3g} {:>8} {:>6}\n",
        r["kernel"].get<std::string>(), r["backend"].get<std::string>(), device,
        r["targets"].get<std::size_t>(), sec["min"].get<double>(), sec["median"].get<double>(),
        sec["max"].get<double>(), r["cell_azimuths_per_second"].get<double>(),
        r["speedup_vs_cpu"].is_null() ? "-"
                                      : fmt::format("{:.2f}x", r["speedup_vs_cpu"].get<double>()),
        r["same_as_cpu"].is_null() ? "-" : (r["same_as_cpu"].get<bool>() ? "same" : "DIFFER"));
  }
}

}  // namespace

void add_bench_command(CLI::App& app, const GlobalOptions& global) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand(
      "bench",
      "Time every kernel on every backend that runs here (cpu, vulkan) on a DSM or a synthetic\n"
      "city: min/median/max over repeats after a warm-up, cell-azimuths per second, speed-up\n"
      "over the cpu backend, and whether the masks are bit-identical to the cpu's.\n"
      "  umbra bench --size 2000 --azimuth-step 1\n"
      "  umbra bench data/gothenburg/DSM_KRbig.tif --json\n"
      "  umbra --threads 2 bench --size 8000 --targets 200000 --backends cpu,vulkan");
  cmd->add_option("dsm", o->dsm, "DSM to time on (default: a synthetic city of --size)");
  cmd->add_option("--size", o->size, "Synthetic city: cells on a side")->capture_default_str();
  cmd->add_option("--cell-size", o->cell_size, "Synthetic city: cell size in metres")
      ->capture_default_str()
      ->check(finite_in(0.01, 1000, "m"));
  cmd->add_option("--seed", o->seed, "Synthetic city: random seed")->capture_default_str();
  cmd->add_option("--backends", o->backends,
                  "Comma-separated backends (default: every one that runs here; one named here "
                  "must run)")
      ->delimiter(',')
      ->check(CLI::IsMember({"cpu", "vulkan"}));
  cmd->add_option("--kernel", o->kernels, "Kernels to time (so far: sem)")->delimiter(',');
  add_sem_flags(cmd, o->sem);
  cmd->add_option("--targets", o->targets,
                  "Time this many target cells, the same on every backend (whole rows spread "
                  "over the grid; 0: every cell). Default: as many as --seconds allows")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{10'000'000'000}));
  cmd->add_option("--seconds", o->seconds,
                  "Time budget per kernel and backend without --targets: a probe run sizes the "
                  "input so that the warm-up and timed runs take about this long")
      ->capture_default_str()
      ->check(finite_in(0.1, 3600, "s"));
  cmd->add_option("--repeat", o->repeat, "Timed runs")->capture_default_str();
  cmd->add_option("--warmup", o->warmup, "Untimed runs first (pipeline builds, caches)")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "Machine-readable output");
  cmd->callback([o, &global] {
    apply_global_options(global);
    run_bench(*o, global);
  });
}

}  // namespace umbra::cli

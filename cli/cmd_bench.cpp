// umbra bench: every kernel on every backend that runs here, on a DSM or a synthetic city, timed
// after a warm-up, with the outputs checksummed so the table also shows parity.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/commands.hpp"
#include "cli/number_checks.hpp"
#include "cli/sem_flags.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "mapping/crossing_bench.hpp"
#include "raster/gdal_io.hpp"
#include "raster/kernel_bench.hpp"
#include "raster/synthetic_city.hpp"
#include "voxel/voxel_bench.hpp"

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
  for (const std::string& k : o.kernels) {
    bool known = false;
    for (const kernels::KernelFamily family : kernels::kAllFamilies)
      known = known || kernels::family_name(family) == k;
    if (!known)
      fail("bench: --kernel '{}' is unknown (kernels: sem, voxel_rays, footprint_rays)", k);
  }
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
  raster::BenchBudget budget;
  budget.items = o.targets;
  budget.seconds = o.seconds;
  budget.repeat = o.repeat;
  budget.warmup = o.warmup;
  // Every family of the registry that --kernel names.
  std::vector<std::unique_ptr<raster::FamilyBench>> benches;
  for (const kernels::KernelFamily family : kernels::kAllFamilies) {
    if (std::find(o.kernels.begin(), o.kernels.end(), kernels::family_name(family)) ==
        o.kernels.end())
      continue;
    switch (family) {
      case kernels::KernelFamily::sem:
        benches.push_back(raster::make_sem_bench(dsm, settings, budget));
        break;
      case kernels::KernelFamily::voxel_rays:
        benches.push_back(voxel::make_voxel_bench(budget));
        break;
      case kernels::KernelFamily::footprint_rays:
        benches.push_back(mapping::make_crossing_bench(budget));
        break;
    }
  }
  log::info("bench: {}, {} azimuths, method {}, {}", input, settings.azimuth_count(), o.sem.method,
            o.targets ? fmt::format("{} targets", benches.front()->checked())
                      : fmt::format("targets sized to --seconds {:g} per backend", o.seconds));

  auto backends = open_backends(o, global);
  std::vector<raster::BenchMeasurement> results;
  for (auto& bench : benches)
    for (auto& backend : backends) {
      if (const auto why = bench->skip_reason(*backend)) {
        log::warn("bench: skipping {} on {}: {}", kernels::family_name(bench->family()),
                  backend->name(), *why);
        continue;
      }
      results.push_back(bench->measure(*backend));
    }
  // With a fixed size every target is checked, so `checked` is also the size timed.
  const std::size_t checked = benches.front()->checked();

  // The cpu backend's rate and checksum per family: the reference of the other backends.
  std::map<std::string, std::pair<double, std::uint64_t>> cpu_reference;
  for (const raster::BenchMeasurement& m : results)
    if (m.backend == "cpu" && !cpu_reference.count(m.family))
      cpu_reference[m.family] = {m.work / median(m.seconds), m.checksum};
  nlohmann::json doc;
  doc["input"] = {
      {"description", input},
      {"width", dsm.width()},
      {"height", dsm.height()},
      {"targets", o.targets ? nlohmann::json(checked) : nlohmann::json(nullptr)},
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
  for (const raster::BenchMeasurement& m : results) {
    const double med = median(m.seconds);
    const bool sem = m.family == "sem";
    // SEM counts targets and cell-azimuths; the voxel family rays and voxel updates.
    const char* items = sem ? "targets" : "rays";
    const char* work = sem ? "cell_azimuths" : "voxel_updates";
    nlohmann::json r = {
        {items, m.items},
        {work, m.work},
        {"kernel", m.family},
        {"backend", m.backend},
        {"device", m.device},
        {"seconds",
         {{"min", *std::min_element(m.seconds.begin(), m.seconds.end())},
          {"median", med},
          {"max", *std::max_element(m.seconds.begin(), m.seconds.end())}}},
        {std::string(work) + "_per_second", m.work / med},
        {"work_per_second", m.work / med},
        {"items", m.items},
        {"checksum", fmt::format("{:016x}", m.checksum)},
    };
    // Throughput against throughput: the backends may have timed different sizes.
    const auto ref = cpu_reference.find(m.family);
    r["speedup_vs_cpu"] = ref != cpu_reference.end()
                              ? nlohmann::json(m.work / med / ref->second.first)
                              : nlohmann::json(nullptr);
    r["same_as_cpu"] = ref != cpu_reference.end() ? nlohmann::json(m.checksum == ref->second.second)
                                                  : nlohmann::json(nullptr);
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
      o.targets ? fmt::format("{} targets", checked)
                : fmt::format("targets sized to about {:g} s per backend (--seconds)", o.seconds),
      checked);
  // The work unit: cell-azimuths (sem), voxel updates (voxel_rays), or mixed.
  bool all_sem = true, all_voxel = true;
  for (const auto& r : doc["results"]) {
    all_sem = all_sem && r["kernel"] == "sem";
    all_voxel = all_voxel && r["kernel"] == "voxel_rays";
  }
  std::cout << fmt::format("{:<10} {:<7} {:<40} {:>9} {:>8} {:>8} {:>8} {:>11} {:>8} {:>6}\n",
                           "kernel", "backend", "device", all_voxel ? "rays" : "targets", "min s",
                           "median s", "max s",
                           all_sem     ? "cell-az/s"
                           : all_voxel ? "updates/s"
                                       : "work/s",
                           "vs cpu", "parity");
  for (const auto& r : doc["results"]) {
    std::string device = r["device"].get<std::string>();
    if (device.size() > 40) device = device.substr(0, 37) + "...";
    const auto& sec = r["seconds"];
    std::cout << fmt::format(
        "{:<10} {:<7} {:<40} {:>9} {:>8.3f} {:>8.3f} {:>8.3f} {:>11.3g} {:>8} {:>6}\n",
        r["kernel"].get<std::string>(), r["backend"].get<std::string>(), device,
        r["items"].get<std::size_t>(), sec["min"].get<double>(), sec["median"].get<double>(),
        sec["max"].get<double>(), r["work_per_second"].get<double>(),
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
  cmd->add_option("--kernel", o->kernels,
                  "Kernels to time: sem (a DSM's masks), voxel_rays (a synthetic GNSS ray set, one "
                  "noisy-OR pass), footprint_rays (signal paths against 160 synthetic footprints)")
      ->delimiter(',');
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

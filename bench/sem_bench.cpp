// SEM throughput on the bundled real DSMs: the paper's per-ray march (scalar), the same march
// eight targets at a time (SIMD, backend --method naive), and the pyramid march (default).
// All three give bit-identical masks (tests/test_sem_reference.cpp); only the time differs.
//   build/bench/sem_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "kernels/backend.hpp"
#include "kernels/cpu/sem_march.hpp"
#include "raster/gdal_io.hpp"

namespace {
using namespace umbra;

struct Dataset {
  const char* file;
  double step_deg;
};
const Dataset kDatasets[] = {{"gothenburg/DSM_KRbig.tif", 1.0}, {"bilbao/BDSM.tif", 45.0}};

struct Loaded {
  raster::Raster<float> dsm;
  std::vector<CellIndex> targets;
};

const Loaded& load(int index) {
  static std::vector<std::unique_ptr<Loaded>> cache(std::size(kDatasets));
  if (!cache[index]) {
    auto l = std::make_unique<Loaded>();
    l->dsm = raster::RasterSource::open(std::string(UMBRA_DATA_DIR) + "/" + kDatasets[index].file,
                                        raster::GridCheck::metric_north_up)
                 .read_all();
    for (std::int64_t r = 0; r < l->dsm.height(); ++r)
      for (std::int64_t c = 0; c < l->dsm.width(); ++c) l->targets.push_back({r, c});
    cache[index] = std::move(l);
  }
  return *cache[index];
}

enum class Variant { scalar_naive, naive, pyramid };

void BM_Sem(benchmark::State& state, int dataset, Variant variant) {
  const Loaded& l = load(dataset);
  kernels::SemSettings s;
  s.azimuth_step_deg = kDatasets[dataset].step_deg;
  s.method = variant == Variant::pyramid ? kernels::SemMethod::pyramid : kernels::SemMethod::naive;
  s.pyramid_min_ray = 0;  // the pyramid itself, even where the default would march in full
  const kernels::HeightGrid grid{l.dsm.view(), l.dsm.georef.transform.cell_width_m,
                                 l.dsm.georef.transform.cell_height_m};
  const std::size_t n = l.targets.size() * static_cast<std::size_t>(s.azimuth_count());
  std::vector<float> elevation(n);
  std::vector<std::uint8_t> edge(n);
  auto backend = kernels::make_cpu_backend();
  const kernels::RayTable rays(s, grid);
  for (auto _ : state) {
    if (variant == Variant::scalar_naive) {
      tbb::parallel_for(std::size_t{0}, l.targets.size(), [&](std::size_t i) {
        const CellIndex t = l.targets[i];
        const float h0 = grid.heights(t.row, t.col);
        for (int a = 0; a < s.azimuth_count(); ++a) {
          const int end = rays.first_outside(a, t);
          elevation[i * s.azimuth_count() + a] = static_cast<float>(
              std::atan(kernels::cpu::march_naive(rays, a, grid, t, h0, 1, end, -INFINITY)));
        }
      });
    } else {
      backend->get<kernels::SemKernel>().run(grid, l.targets, s, {elevation, edge, {}, {}});
    }
    benchmark::DoNotOptimize(elevation.data());
  }
  state.counters["cell_azimuths_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["cells"] = static_cast<double>(l.targets.size());
  state.counters["azimuths"] = s.azimuth_count();
}

void register_all() {
  const std::pair<Variant, const char*> variants[] = {{Variant::scalar_naive, "scalar_naive"},
                                                      {Variant::naive, "naive_simd"},
                                                      {Variant::pyramid, "pyramid"}};
  for (int d = 0; d < static_cast<int>(std::size(kDatasets)); ++d)
    for (const auto& [variant, name] : variants)
      benchmark::RegisterBenchmark((std::string("sem/") + kDatasets[d].file + "/" + name).c_str(),
                                   [d, v = variant](benchmark::State& st) { BM_Sem(st, d, v); })
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(3);
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}

// --method sweep against the default pyramid march on a DSM: time of each (bulk, every cell)
// and the distribution of their differences (the two sample the DSM differently).
//   build/bench/sweep_vs_march data/gothenburg/DSM_KRbig.tif 1
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  if (argc < 3) {
    fmt::print(stderr, "usage: sweep_vs_march DSM STEP_DEG\n");
    return 2;
  }
  const auto dsm =
      raster::RasterSource::open(argv[1], raster::GridCheck::metric_north_up).read_all();
  const kernels::HeightGrid grid{dsm.view(), dsm.georef.transform.cell_width_m,
                                 dsm.georef.transform.cell_height_m};
  std::vector<CellIndex> targets;
  for (std::int64_t r = 0; r < dsm.height(); ++r)
    for (std::int64_t c = 0; c < dsm.width(); ++c) targets.push_back({r, c});
  kernels::SemSettings s;
  s.azimuth_step_deg = std::stod(argv[2]);
  const std::size_t n = targets.size() * static_cast<std::size_t>(s.azimuth_count());
  auto backend = kernels::make_cpu_backend();
  auto run = [&](kernels::SemMethod method, std::vector<float>& out) {
    s.method = method;
    out.resize(n);
    std::vector<std::uint8_t> edge(n);
    const auto t0 = std::chrono::steady_clock::now();
    backend->get<kernels::SemKernel>().run(grid, targets, s, {out, edge, {}, {}});
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<float> march, sweep;
  const double t_march = run(kernels::SemMethod::pyramid, march);
  const double t_sweep = run(kernels::SemMethod::sweep, sweep);
  std::vector<double> diff;
  for (std::size_t i = 0; i < n; ++i)
    if (march[i] > -90.0f && !std::isnan(march[i])) diff.push_back(std::fabs(march[i] - sweep[i]));
  std::sort(diff.begin(), diff.end());
  auto q = [&](double p) {
    return diff[static_cast<std::size_t>(p * static_cast<double>(diff.size() - 1))];
  };
  fmt::print("{}: {} cells x {} azimuths, {}\n", argv[1], targets.size(), s.azimuth_count(),
             backend->device_name());
  fmt::print(
      "pyramid march {:.3f} s ({:.3g} cell-azimuths/s), sweep {:.3f} s ({:.3g}/s): sweep "
      "{:.2f}x faster\n",
      t_march, static_cast<double>(n) / t_march, t_sweep, static_cast<double>(n) / t_sweep,
      t_march / t_sweep);
  fmt::print("|sweep - march|: median {:.3f} deg, p90 {:.3f}, p99 {:.3f}, max {:.2f}\n", q(0.5),
             q(0.9), q(0.99), q(1.0));
}

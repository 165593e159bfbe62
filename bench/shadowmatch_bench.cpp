// Times shadow matching against the targets (docs/shadowmatch.md): the boundaries of a
// 100 m x 100 m area at 1 m (10^4 candidates) from the DSM, and one epoch's scores over them
// with 40 satellites once the boundaries exist; against a naive matcher that recomputes the
// boundaries every epoch (what a cache-less implementation pays), in the same run.
//   shadowmatch_bench DSM DTM --centre X,Y [--epochs 200] [--satellites 40]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>

#include "core/counter_rng.hpp"
#include "kernels/backend.hpp"
#include "positioning/building_boundaries.hpp"
#include "positioning/shadow_matching.hpp"
#include "raster/points.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  CLI::App app{"Shadow-matching timings"};
  std::string dsm_path, dtm_path, centre = "147827,6398668";
  int epochs = 200, satellites = 40;
  app.add_option("dsm", dsm_path)->required();
  app.add_option("dtm", dtm_path)->required();
  app.add_option("--centre", centre);
  app.add_option("--epochs", epochs);
  app.add_option("--satellites", satellites);
  CLI11_PARSE(app, argc, argv);
  const auto dsm = raster::RasterSource::open(dsm_path, raster::GridCheck::metric_north_up);
  const auto heights = dsm.read_all();
  const auto dtm =
      raster::RasterSource::open(dtm_path, raster::GridCheck::metric_north_up).read_all();
  const auto c = raster::parse_point(centre, "--centre");
  kernels::SemSettings sem;
  sem.observer_height_m = 1.5;
  sem.max_distance_m = 500;
  auto backend = kernels::make_cpu_backend();
  using Clock = std::chrono::steady_clock;
  const auto seconds = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  std::vector<std::pair<std::int64_t, std::int64_t>> cells;
  // Exactly 100 x 100 nodes of the 1 m lattice, south-west corner 50 m from the centre.
  const positioning::Lattice l = positioning::dsm_lattice(heights.georef, 1.0);
  for (std::int64_t j = std::llround((c.y - 50 - l.y0)); j < std::llround((c.y + 50 - l.y0)); ++j)
    for (std::int64_t i = std::llround((c.x - 50 - l.x0)); i < std::llround((c.x + 50 - l.x0)); ++i)
      cells.emplace_back(i, j);
  // Every cell a candidate (no building test), so the area really holds 10^4 boundaries.
  auto t = Clock::now();
  positioning::DsmBoundaries store(dsm, heights, &dtm, sem, {1.0, 1e9, {}}, *backend);
  const auto found = store.candidates(cells);
  const double boundary_s = seconds(t);
  std::vector<const std::uint8_t*> boundaries;
  for (const auto& f : found)
    if (f.boundary) boundaries.push_back(f.boundary);
  const CounterRng rng(7);
  positioning::ShadowSettings s;
  double checksum = 0;
  t = Clock::now();
  for (int e = 0; e < epochs; ++e) {
    std::vector<positioning::EpochSignal> sigs;
    for (int k = 0; k < satellites; ++k) {
      const auto id = static_cast<std::uint64_t>(e * satellites + k);
      const bool received = rng.uniform(1, id) < 0.7;
      sigs.push_back({360 * rng.uniform(2, id), 10 + 80 * rng.uniform(3, id),
                      received ? 15 + 30 * rng.uniform(4, id) : NAN, received});
    }
    for (const auto* b : boundaries)
      checksum += positioning::epoch_log_likelihood(b, store.azimuth_count(), 1.0, sigs, s);
  }
  const double per_epoch_s = seconds(t) / epochs;
  fmt::print(
      "| {} candidates ({} cells asked), {} satellites | boundaries {:.3f} s (target < 1 s) | "
      "scoring {:.2f} ms/epoch (target < 50 ms) | naive (boundaries every epoch) {:.3f} s/epoch "
      "| cached / naive {:.0f}x faster | checksum {:.6g} |\n",
      boundaries.size(), cells.size(), satellites, boundary_s, 1e3 * per_epoch_s,
      boundary_s + per_epoch_s, (boundary_s + per_epoch_s) / per_epoch_s, checksum);
  return 0;
}

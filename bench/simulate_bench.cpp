// Throughput of the signal simulator on the bundled Gothenburg DSM: static receivers at street
// points observing at 1 Hz (positions repeat, so each SEM is computed once), against a naive
// simulator that re-marches the receiver's SEM at every epoch. Rows go to a counting sink: the
// CSV writing of `umbra simulate` is timed separately (it is disk bound).
//   simulate_bench DSM NAV [RECEIVERS] [SECONDS]
#include <fmt/format.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <sstream>

#include "gnss/dsm_frame.hpp"
#include "gnss/rinex_nav.hpp"
#include "kernels/backend.hpp"
#include "sim/simulator.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace umbra;
  if (argc < 3) {
    std::fprintf(stderr, "usage: simulate_bench DSM NAV [RECEIVERS] [SECONDS]\n");
    return 2;
  }
  const int receivers = argc > 3 ? std::atoi(argv[3]) : 10;
  const double seconds = argc > 4 ? std::atof(argv[4]) : 3600;
  const auto dsm = raster::RasterSource::open(argv[1], raster::GridCheck::metric_north_up);
  gnss::BroadcastOrbits orbits;
  orbits.add(gnss::read_rinex_nav(argv[2]));
  orbits.finish();
  const gnss::GpsSeconds start = std::floor(*orbits.median_reference_time() / 3600.0) * 3600.0;
  const raster::Georef& g = dsm.georef();
  // Receivers on a diagonal across the DSM's middle half.
  std::vector<raster::WorldPoint> points;
  for (int i = 0; i < receivers; ++i) {
    const double u = 0.25 + 0.5 * (i + 0.5) / receivers;
    points.push_back({std::to_string(i),
                      g.transform.col_centre_x(static_cast<std::int64_t>(u * g.width)),
                      g.transform.row_centre_y(static_cast<std::int64_t>(u * g.height))});
  }
  const sim::ReceiverPlan plan = sim::static_receivers(points, {start, start + seconds - 1, 1.0});
  const gnss::Vec3 site = gnss::EcefToDsm(dsm).to_ecef(points[0].x, points[0].y, 0);
  sim::SimulationSettings settings;
  settings.sem.observer_height_m = 1.5;
  const auto backend = kernels::make_cpu_backend();

  auto t = Clock::now();
  const gnss::SkyTable sky(orbits, site, start, start + seconds + 30, 30);
  const double sky_s = since(t);
  std::printf("Gothenburg %lld x %lld, %d static receivers x %.0f epochs (1 Hz), %zu satellites\n",
              static_cast<long long>(g.width), static_cast<long long>(g.height), receivers, seconds,
              sky.satellites().size());
  std::printf("sky table (30 s nodes): %.3f s\n", sky_s);
  for (int threads : {0, 1, 2}) {  // 0: a warm-up run (first-touch pages, PROJ set-up)
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, std::max(threads, 1));
    std::uint64_t rows = 0;
    t = Clock::now();
    const sim::SimulationStats stats =
        sim::simulate(dsm, sky, plan, settings, *backend,
                      [&](std::span<const sim::SimulatedObservation> r) { rows += r.size(); });
    const double total = since(t);
    if (threads == 0) continue;
    std::printf(
        "umbra simulate, %d thread%s: %llu observations in %.3f s (SEM %.3f s): %.2f M obs/s, "
        "%.2f M obs/s per core\n",
        threads, threads > 1 ? "s" : "", static_cast<unsigned long long>(rows), total,
        stats.sem_seconds, rows / total / 1e6, rows / total / 1e6 / threads);
  }
  {
    // With the CSV formatted into memory, both threads.
    std::ostringstream out;
    std::uint64_t rows = 0;
    t = Clock::now();
    sim::simulate(dsm, sky, plan, settings, *backend,
                  [&](std::span<const sim::SimulatedObservation> r) {
                    rows += r.size();
                    sim::write_simulated_csv_rows(out, r, plan);
                  });
    const double total = since(t);
    std::printf("with the CSV formatted to memory, 2 threads: %.2f M obs/s (%.0f MB)\n",
                rows / total / 1e6, out.tellp() / 1e6);
  }
  {
    // Naive: the SEM re-marched at every epoch (first 200 epochs of one receiver).
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    const sim::ReceiverPlan one =
        sim::static_receivers(std::span(points).first(1), {start, start + 199, 1.0});
    std::uint64_t rows = 0;
    t = Clock::now();
    for (const sim::ReceiverEpoch& e : one.epochs) {
      sim::ReceiverPlan single;
      single.names = one.names;
      single.epochs = {e};
      sim::simulate(dsm, sky, single, settings, *backend,
                    [&](std::span<const sim::SimulatedObservation> r) { rows += r.size(); });
    }
    const double total = since(t);
    std::printf("naive (SEM re-marched every epoch), 1 thread: %.4f M obs/s\n", rows / total / 1e6);
  }
  return 0;
}

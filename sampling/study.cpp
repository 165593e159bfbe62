#include "sampling/study.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <mutex>

#include "core/angles.hpp"
#include "core/counter_rng.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "raster/footprint_geometry.hpp"
#include "sampling/metrics.hpp"

namespace umbra::sampling {
namespace {

constexpr std::uint64_t kPlaceStream = 11, kTimeStream = 12;

void validate(const StudySettings& s) {
  if (s.observer_epochs == 0 || s.observer_epochs > 4'000'000'000ull)
    fail("--n must be in 1 .. 4e9 (got {})", s.observer_epochs);
  if (!(s.building_side_m > 0) || !(s.area_side_m > s.building_side_m))
    fail("the observation area ({} m) must be larger than the building ({} m)", s.area_side_m,
         s.building_side_m);
  if (!(s.building_height_m > 0)) fail("--height must be > 0 m");
  for (double h : s.curve_heights_m)
    if (!(h > 0)) fail("--curve-heights must be > 0 m");
  if (!(s.cutoff_deg >= 0 && s.cutoff_deg < 90)) fail("--cutoff must be in [0, 90) degrees");
  if (!(s.antenna_height_m >= 0 && s.antenna_height_m < 100))
    fail("--antenna-height must be in [0, 100) m");
  if (!(s.distance_bin_m > 0)) fail("--bin must be > 0 m");
  if (!(s.end > s.start)) fail("the study needs a time span longer than 0 s");
}

struct Accumulator {
  std::uint64_t observations = 0;
  std::array<std::uint64_t, 6> counts{};
  std::vector<std::uint64_t> bin_observations;
  std::vector<std::vector<std::array<std::uint64_t, kCurveDistances.size()>>> bin_contributing;
  std::array<std::uint64_t, 90> elevation{};
};

}  // namespace

StudyResult run_sampling_study(const gnss::SkyTable& sky, const StudySettings& s) {
  validate(s);
  const double half = s.building_side_m / 2, area_half = s.area_side_m / 2;
  const raster::PlanPolygon building =
      raster::make_plan_polygon({{{-half, -half}, {half, -half}, {half, half}, {-half, half}}});
  const std::size_t bins =
      static_cast<std::size_t>(std::ceil(std::hypot(area_half, area_half) / s.distance_bin_m));
  const CounterRng rng(s.seed);
  const std::size_t heights = s.curve_heights_m.size();

  std::vector<BinomialRow> rows(s.observer_epochs);
  constexpr std::uint64_t kBlock = 8192;
  const std::uint64_t blocks = (s.observer_epochs + kBlock - 1) / kBlock;
  std::mutex merge_mutex;
  Accumulator total;
  total.bin_observations.assign(bins, 0);
  total.bin_contributing.assign(heights, std::vector<std::array<std::uint64_t, 4>>(bins));
  Progress progress("sampling study", s.observer_epochs);

  tbb::parallel_for(std::uint64_t{0}, blocks, [&](std::uint64_t b) {
    Accumulator acc;
    acc.bin_observations.assign(bins, 0);
    acc.bin_contributing.assign(heights, std::vector<std::array<std::uint64_t, 4>>(bins));
    std::vector<gnss::SkyDirection> dirs;
    const std::uint64_t first = b * kBlock, last = std::min(first + kBlock, s.observer_epochs);
    for (std::uint64_t i = first; i < last; ++i) {
      double x = 0, y = 0;
      for (std::uint64_t attempt = 0;; ++attempt) {  // uniform outside the building
        x = -area_half + s.area_side_m * rng.uniform(kPlaceStream, i, attempt, 0);
        y = -area_half + s.area_side_m * rng.uniform(kPlaceStream, i, attempt, 1);
        if (!raster::contains(building, x, y)) break;
      }
      const double t = s.start + (s.end - s.start) * rng.uniform(kTimeStream, i);
      sky.directions_at(t, s.cutoff_deg, dirs);
      const double distance = raster::distance_to(building, x, y);
      const std::size_t bin =
          std::min(bins - 1, static_cast<std::size_t>(distance / s.distance_bin_m));
      std::uint32_t hits = 0;
      for (const gnss::SkyDirection& d : dirs) {
        ++acc.elevation[std::min(89, static_cast<int>(d.el_deg))];
        ++acc.bin_observations[bin];
        const double az = deg_to_rad(d.az_deg);
        const raster::RayHit hit = raster::first_entry(building, x, y, std::sin(az), std::cos(az));
        if (hit.kind != raster::RayHitKind::enters) continue;
        ++hits;
        const double z = s.antenna_height_m + hit.distance_m * std::tan(deg_to_rad(d.el_deg));
        const double dz = std::abs(z - s.building_height_m);
        for (std::size_t k = 0; k < kIntersectionDistances.size(); ++k)
          acc.counts[k] += dz <= kIntersectionDistances[k];
        for (std::size_t h = 0; h < heights; ++h)
          for (std::size_t k = 0; k < kCurveDistances.size(); ++k)
            acc.bin_contributing[h][bin][k] +=
                std::abs(z - s.curve_heights_m[h]) <= kCurveDistances[k];
      }
      acc.observations += dirs.size();
      rows[i] = {std::log(1.0 + distance), hits, static_cast<std::uint32_t>(dirs.size())};
    }
    progress.advance(last - first);
    const std::lock_guard lock(merge_mutex);  // integer sums: the order does not matter
    total.observations += acc.observations;
    for (std::size_t k = 0; k < 6; ++k) total.counts[k] += acc.counts[k];
    for (std::size_t j = 0; j < bins; ++j) {
      total.bin_observations[j] += acc.bin_observations[j];
      for (std::size_t h = 0; h < heights; ++h)
        for (std::size_t k = 0; k < 4; ++k)
          total.bin_contributing[h][j][k] += acc.bin_contributing[h][j][k];
    }
    for (std::size_t e = 0; e < 90; ++e) total.elevation[e] += acc.elevation[e];
  });
  progress.finish();

  StudyResult r;
  r.observer_epochs = s.observer_epochs;
  r.observations = total.observations;
  if (r.observations == 0) fail("no satellite above the {} deg cut-off in the span", s.cutoff_deg);
  r.counts = total.counts;
  r.bin_observations = std::move(total.bin_observations);
  r.bin_contributing = std::move(total.bin_contributing);
  r.elevation_histogram = total.elevation;
  r.logit = fit_logistic(rows);
  return r;
}

}  // namespace umbra::sampling

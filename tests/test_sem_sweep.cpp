// --method sweep against a brute-force march of its own sampling (exact up to float rounding),
// and its agreement with the default march on a real DSM.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "kernels/backend.hpp"
#include "kernels/cpu/sem_sweep.hpp"
#include "raster/gdal_io.hpp"
#include "tests/sem_test_util.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

raster::Raster<float> gothenburg() {
  return raster::RasterSource::open(test::data_dir() / "gothenburg/DSM_KRbig.tif",
                                    raster::GridCheck::metric_north_up)
      .read_all();
}

// Every cell of the target's sweep line ahead of it, at its distance along the azimuth.
double brute_force_sweep_deg(const kernels::HeightGrid& grid, CellIndex t, double az, double h0) {
  double best = -INFINITY;
  for (const CellIndex c : kernels::cpu::sweep_line_ahead(grid, az, t)) {
    const float h = grid.heights(c.row, c.col);
    if (std::isnan(h)) continue;
    best = std::max(best, (h - h0) / kernels::cpu::along_azimuth_m(grid, az, t, c));
  }
  return rad_to_deg(std::atan(best));
}

TEST(SemSweep, EqualsBruteForceOfItsOwnSampling) {
  const auto dsm = gothenburg();
  const kernels::HeightGrid grid{dsm.view(), 1.0, 1.0};
  auto backend = kernels::make_cpu_backend();
  for (double observer : {0.0, 2.0}) {
    kernels::SemSettings s;
    s.azimuth_step_deg = 7.5;
    s.observer_height_m = observer;
    s.method = kernels::SemMethod::sweep;
    std::vector<CellIndex> targets;
    for (int i = 0; i < 60; ++i)
      targets.push_back({(i * 37 + 3) % dsm.height(), (i * 61 + 5) % dsm.width()});
    const auto run = test::run_sem(dsm, targets, s, *backend, false);
    for (std::size_t t = 0; t < targets.size(); ++t)
      for (int a = 0; a < s.azimuth_count(); ++a) {
        const double h0 = dsm.at(targets[t].row, targets[t].col) + observer;
        const double expected = brute_force_sweep_deg(grid, targets[t], s.azimuth_deg(a), h0);
        ASSERT_NEAR(run.elevation_deg[t * s.azimuth_count() + a], expected, 1e-4)
            << "observer " << observer << " target " << t << " azimuth " << s.azimuth_deg(a);
      }
  }
}

TEST(SemSweep, SingleTowerOnItsLineGivesAtan) {
  auto dsm = test::flat_dsm(61, 61, 0.0f);
  dsm.at(30, 50) = 20.0f;  // 20 m east of the target
  kernels::SemSettings s;
  s.azimuth_step_deg = 90.0;
  s.method = kernels::SemMethod::sweep;
  auto backend = kernels::make_cpu_backend();
  const auto run = test::run_sem(dsm, {{30, 30}}, s, *backend, false);
  EXPECT_NEAR(run.elevation_deg[1], 45.0, 1e-5);
  EXPECT_NEAR(run.elevation_deg[0], 0.0, 1e-6);
}

TEST(SemSweep, AgreesWithTheMarchOnARealDsm) {
  const auto dsm = gothenburg();
  auto backend = kernels::make_cpu_backend();
  kernels::SemSettings s;
  s.azimuth_step_deg = 5.0;
  const auto targets = test::all_cells(dsm.width(), dsm.height());
  const auto march = test::run_sem(dsm, targets, s, *backend, false);
  s.method = kernels::SemMethod::sweep;
  const auto sweep = test::run_sem(dsm, targets, s, *backend, false);
  std::vector<double> diff;
  for (std::size_t i = 0; i < march.elevation_deg.size(); ++i)
    if (march.elevation_deg[i] > -90.0f)
      diff.push_back(std::fabs(march.elevation_deg[i] - sweep.elevation_deg[i]));
  std::sort(diff.begin(), diff.end());
  // Lines fixed to the grid instead of rays from each target, distances along the azimuth
  // instead of between centres: the two agree closely except where the masking cell is within
  // a few cells (measured: median 0.02 deg, p90 2.6 deg; docs/sem.md).
  EXPECT_LT(diff[diff.size() / 2], 0.1);
  EXPECT_LT(diff[diff.size() * 9 / 10], 3.5);
}

// A strip of rows swept alone gives every cell the value of the whole-grid sweep, bit for bit,
// at every azimuth class (rows or columns as the major axis, both directions, steep and shallow
// lines) and any strip height, including one row and strips that end at the grid's edge.
TEST(SemSweep, StripsEqualTheWholeGridSweep) {
  const auto dsm = gothenburg();
  const kernels::HeightGrid grid{dsm.view(), 1.0, 1.0};
  const std::int64_t w = dsm.width(), h = dsm.height();
  std::vector<float> whole(static_cast<std::size_t>(w * h)), strip;
  for (double az : {0.0, 17.0, 45.0, 80.0, 90.0, 133.0, 180.0, 222.5, 270.0, 301.0, 359.0}) {
    kernels::cpu::sweep_azimuth(grid, az, 1.5, whole.data());
    for (const auto& [begin, rows] : std::vector<std::pair<std::int64_t, std::int64_t>>{
             {0, 1}, {0, 50}, {37, 64}, {h / 2, 1}, {h - 100, 100}, {h - 1, 1}}) {
      strip.assign(static_cast<std::size_t>(rows * w), 12345.0f);
      kernels::cpu::sweep_azimuth(grid, az, 1.5, begin, begin + rows, strip.data());
      for (std::int64_t r = 0; r < rows; ++r)
        for (std::int64_t c = 0; c < w; ++c) {
          const float a = whole[(begin + r) * w + c], b = strip[r * w + c];
          ASSERT_TRUE(a == b || (std::isnan(a) && std::isnan(b)))
              << "azimuth " << az << " strip " << begin << "+" << rows << " cell " << begin + r
              << "," << c << ": " << a << " vs " << b;
        }
    }
  }
}

// Through the kernel: a plan sweeping strips of 40 rows, asked for targets in strips out of
// order (each miss sweeps a new strip), gives the masks of the whole-grid plan.
TEST(SemSweep, KernelStripsGiveTheWholeGridMasks) {
  const auto dsm = gothenburg();
  auto backend = kernels::make_cpu_backend();
  kernels::SemSettings s;
  s.azimuth_step_deg = 15.0;
  s.method = kernels::SemMethod::sweep;
  std::vector<CellIndex> targets;
  for (std::int64_t r : {dsm.height() - 3, std::int64_t{5}, dsm.height() / 2, std::int64_t{41}})
    for (std::int64_t c = 0; c < dsm.width(); c += 7) targets.push_back({r, c});
  const auto whole = test::run_sem(dsm, targets, s, *backend, false);
  s.sweep_strip_rows = 40;
  kernels::SemKernel& sem = backend->get<kernels::SemKernel>();
  const auto plan = sem.prepare({dsm.view(), 1.0, 1.0}, s);
  const std::size_t per_row = static_cast<std::size_t>(dsm.width() + 6) / 7;
  std::vector<float> elevation(targets.size() * static_cast<std::size_t>(s.azimuth_count()));
  for (std::size_t first = 0; first < targets.size(); first += per_row) {
    const std::size_t n = std::min(per_row, targets.size() - first);
    const std::size_t a = static_cast<std::size_t>(s.azimuth_count());
    sem.run(*plan, std::span<const CellIndex>(targets).subspan(first, n),
            {std::span<float>(elevation).subspan(first * a, n * a), {}, {}, {}});
  }
  ASSERT_EQ(elevation.size(), whole.elevation_deg.size());
  for (std::size_t i = 0; i < elevation.size(); ++i) {
    const float x = elevation[i], y = whole.elevation_deg[i];
    ASSERT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << i << ": " << x << " vs " << y;
  }
}

TEST(SemSweep, RefusesMaxDistanceAndNegativeObserver) {
  kernels::SemSettings s;
  s.method = kernels::SemMethod::sweep;
  s.max_distance_m = 100.0;
  EXPECT_THROW(s.validate(), Error);
  s.max_distance_m = INFINITY;
  s.observer_height_m = -1.0;
  EXPECT_THROW(s.validate(), Error);
}

}  // namespace
}  // namespace umbra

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

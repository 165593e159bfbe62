// The SEM kernel against a brute-force reference on the bundled real DSMs, and the pyramid
// march against the naive one (bit-identical).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/angles.hpp"
#include "kernels/backend.hpp"
#include "kernels/sem_common.h"
#include "raster/gdal_io.hpp"
#include "tests/sem_test_util.hpp"
#include "tests/test_backends.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using kernels::SemMethod;

// Brute force: scan every cell of the grid and keep those that are checkpoints of the ray by
// the paper's definition (one per step of the major axis, on the line rounded to the nearest
// cell), then take max atan(dh / D). Shares nothing with the kernel but the rounding rule.
double brute_force_mask_deg(const raster::Raster<float>& dsm, CellIndex t, double azimuth_deg,
                            double h0, double max_distance_m) {
  const double sx = dsm.georef.transform.cell_width_m, sy = dsm.georef.transform.cell_height_m;
  const double step_col = std::sin(deg_to_rad(azimuth_deg)) / sx;
  const double step_row = -std::cos(deg_to_rad(azimuth_deg)) / sy;
  const bool major_col = std::fabs(step_col) >= std::fabs(step_row);
  const double major = major_col ? step_col : step_row, minor = major_col ? step_row : step_col;
  double best = -INFINITY;
  for (std::int64_t r = 0; r < dsm.height(); ++r)
    for (std::int64_t c = 0; c < dsm.width(); ++c) {
      const double dc = static_cast<double>(c - t.col), dr = static_cast<double>(r - t.row);
      const double m = major_col ? dc : dr, n = major_col ? dr : dc;
      if (m * major <= 0) continue;
      if (umbra_round_half_away(std::fabs(m) * minor / std::fabs(major)) != n) continue;
      const double d = std::hypot(dc * sx, dr * sy);
      if (d > max_distance_m) continue;
      const float h = dsm.at(r, c);
      if (std::isnan(h)) continue;
      best = std::max(best, (h - h0) / d);
    }
  return rad_to_deg(std::atan(best));
}

raster::Raster<float> load(const std::string& relative) {
  return raster::RasterSource::open(test::data_dir() / relative, raster::GridCheck::metric_north_up)
      .read_all();
}

void expect_matches_brute_force(kernels::Backend& backend, const raster::Raster<float>& dsm,
                                double step, double max_distance) {
  kernels::SemSettings s;
  s.azimuth_step_deg = step;
  s.max_distance_m = max_distance;
  s.observer_height_m = 1.5;
  std::vector<CellIndex> targets;
  for (int i = 0; i < 12; ++i)
    targets.push_back({(i * 37 + 11) % dsm.height(), (i * 53 + 7) % dsm.width()});
  s.pyramid_min_ray = 0;
  for (SemMethod method : {SemMethod::naive, SemMethod::pyramid}) {
    s.method = method;
    const auto run = test::run_sem(dsm, targets, s, backend);
    for (std::size_t t = 0; t < targets.size(); ++t) {
      const double h0 = dsm.at(targets[t].row, targets[t].col) + 1.5;
      for (int a = 0; a < s.azimuth_count(); ++a) {
        const double expected =
            brute_force_mask_deg(dsm, targets[t], s.azimuth_deg(a), h0, max_distance);
        ASSERT_NEAR(run.elevation_deg[t * s.azimuth_count() + a], expected, 1e-4)
            << kernels::to_string(method) << " target (" << targets[t].row << ", " << targets[t].col
            << ") azimuth " << s.azimuth_deg(a);
      }
    }
  }
}

// The brute-force bodies run on every backend.
class SemReferenceOnBackend : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { UMBRA_OPEN_BACKEND_OR_SKIP(backend, GetParam()); }
  std::unique_ptr<kernels::Backend> backend;
};

TEST_P(SemReferenceOnBackend, GothenburgMatchesBruteForce) {
  expect_matches_brute_force(*backend, load("gothenburg/DSM_KRbig.tif"), 7.5, INFINITY);
}

TEST_P(SemReferenceOnBackend, AthensWithNodataMatchesBruteForceWithinMaxDistance) {
  expect_matches_brute_force(*backend, load("athens/DSM.tif"), 15.0, 120.0);
}

INSTANTIATE_TEST_SUITE_P(Backends, SemReferenceOnBackend,
                         ::testing::ValuesIn(test::kernel_backends()),
                         [](const auto& param_info) { return param_info.param; });

void expect_pyramid_identical(const raster::Raster<float>& dsm, double step, double max_distance,
                              double observer) {
  auto backend = kernels::make_cpu_backend();
  kernels::SemSettings s;
  s.azimuth_step_deg = step;
  s.max_distance_m = max_distance;
  s.observer_height_m = observer;
  const auto targets = test::all_cells(dsm.width(), dsm.height());
  s.method = SemMethod::naive;
  const auto naive = test::run_sem(dsm, targets, s, *backend, false);
  s.method = SemMethod::pyramid;
  s.pyramid_min_ray = 0;  // the pyramid on every grid, however short its rays
  const auto pyramid = test::run_sem(dsm, targets, s, *backend, false);
  ASSERT_EQ(naive.elevation_deg.size(), pyramid.elevation_deg.size());
  // Bit-identical, NaN (nodata targets) included.
  EXPECT_EQ(0, std::memcmp(naive.elevation_deg.data(), pyramid.elevation_deg.data(),
                           naive.elevation_deg.size() * sizeof(float)));
  EXPECT_EQ(naive.edge_reached, pyramid.edge_reached);
}

TEST(SemReference, PyramidIsBitIdenticalToNaiveOnGothenburg) {
  expect_pyramid_identical(load("gothenburg/DSM_KRbig.tif"), 1.0, INFINITY, 0.0);
}

TEST(SemReference, PyramidIsBitIdenticalToNaiveOnAthensWithObserverHeight) {
  expect_pyramid_identical(load("athens/DSM.tif"), 5.0, 150.0, 1.7);
}

TEST(SemReference, PyramidIsBitIdenticalToNaiveOnBilbao) {
  expect_pyramid_identical(load("bilbao/BDSM.tif"), 45.0, INFINITY, 0.0);
}

}  // namespace
}  // namespace umbra

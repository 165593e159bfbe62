// Analytic properties of the SEM march (seed 003, eqs. 1-5), for both march methods on every
// backend.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "kernels/backend.hpp"
#include "kernels/sem_common.h"
#include "tests/sem_test_util.hpp"
#include "tests/test_backends.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using kernels::SemMethod;
using kernels::SemSettings;

// Every body runs on every backend (cpu, vulkan) with both march methods.
class SemAnalytic : public ::testing::TestWithParam<std::tuple<std::string, SemMethod>> {
 protected:
  void SetUp() override { UMBRA_OPEN_BACKEND_OR_SKIP(backend, std::get<0>(GetParam())); }
  SemSettings settings(double step = 1.0) const {
    SemSettings s;
    s.azimuth_step_deg = step;
    s.method = std::get<1>(GetParam());
    s.pyramid_min_ray = 0;  // test the pyramid on these small grids too
    return s;
  }
  std::unique_ptr<kernels::Backend> backend;
};

TEST_P(SemAnalytic, FlatDsmGivesZeroEverywhere) {
  constexpr int kWidth = 37, kHeight = 23;
  const auto dsm = test::flat_dsm(kWidth, kHeight, 12.5f);
  const auto cells = test::all_cells(kWidth, kHeight);
  const auto run = test::run_sem(dsm, cells, settings(5.0), *backend);
  const int azimuths = settings(5.0).azimuth_count();
  for (std::size_t t = 0; t < cells.size(); ++t) {
    const bool edge = cells[t].row == 0 || cells[t].col == 0 || cells[t].row == kHeight - 1 ||
                      cells[t].col == kWidth - 1;
    int no_checkpoint = 0;
    for (int a = 0; a < azimuths; ++a) {
      const float el = run.elevation_deg[t * azimuths + a];
      // A ray with no checkpoint (an edge target looking out) reports -90; all others see 0.
      if (el == -90.0f) {
        ++no_checkpoint;
      } else {
        EXPECT_EQ(el, 0.0f) << "target " << t << " azimuth " << a * 5;
      }
    }
    if (edge) {
      EXPECT_GT(no_checkpoint, 0) << "edge target " << t;
    } else {
      EXPECT_EQ(no_checkpoint, 0) << "interior target " << t;
    }
  }
}

TEST_P(SemAnalytic, EdgeTargetLookingOutHasNoCheckpoint) {
  const auto dsm = test::flat_dsm(10, 10, 0.0f);
  const auto run = test::run_sem(dsm, {{0, 5}}, settings(90.0), *backend);
  EXPECT_EQ(run.elevation_deg[0], -90.0f);  // north of row 0: nothing
  EXPECT_EQ(run.elevation_deg[2], 0.0f);    // south: flat ground
  for (int a = 0; a < 4; ++a) EXPECT_EQ(run.edge_reached[a], 1);
}

// A single tower of height h, one cell, on flat ground. The march samples the tower exactly
// when the checkpoint of its major-axis step lands in the tower cell: at major step m the ray's
// minor coordinate is m * slope, so the tower (minor offset n) is hit iff |m*slope - n| < 0.5.
// Then the mask is atan(h / d) with d the centre distance (eqs. 3-5), else 0 (flat ground).
// Independently of the sampling, a hit azimuth must point into the tower cell's square.
TEST_P(SemAnalytic, SingleTowerGivesAtanOnItsAzimuths) {
  constexpr int kSize = 81;
  constexpr double kCell = 2.0;
  constexpr float kTower = 30.0f;
  const CellIndex target{40, 40};
  const std::vector<CellIndex> towers = {
      {40 - 12, 40 + 5}, {40 + 7, 40 - 20}, {40, 40 + 9}, {40 - 17, 40}, {40 + 10, 40 + 10}};
  SemSettings s = settings(0.1);
  for (const CellIndex tower : towers) {
    auto dsm = test::flat_dsm(kSize, kSize, 0.0f, kCell);
    dsm.at(tower.row, tower.col) = kTower;
    const auto run = test::run_sem(dsm, {target}, s, *backend);
    const double dc = static_cast<double>(tower.col - target.col);
    const double dr = static_cast<double>(tower.row - target.row);
    const double d = kCell * std::hypot(dc, dr);
    const double expected = rad_to_deg(std::atan(kTower / d));
    const double bearing = rad_to_deg(std::atan2(dc, -dr));  // clockwise from north
    int hits = 0;
    for (int a = 0; a < s.azimuth_count(); ++a) {
      const double az = s.azimuth_deg(a);
      const double east = std::sin(deg_to_rad(az)), south = -std::cos(deg_to_rad(az));
      const bool major_col = std::fabs(east) >= std::fabs(south);
      const double major = major_col ? east : south, minor = major_col ? south : east;
      const double m = major_col ? dc : dr, n = major_col ? dr : dc;
      const bool ahead = m * major > 0;
      const double miss = std::fabs(std::fabs(m) * minor / std::fabs(major) - n);
      const float el = run.elevation_deg[a];
      if (ahead && miss < 0.5 - 1e-9) {
        EXPECT_NEAR(el, expected, 1e-4) << "azimuth " << az;
        ++hits;
      } else if (!ahead || miss > 0.5 + 1e-9) {
        EXPECT_EQ(el, 0.0f) << "azimuth " << az;
      }
      if (el > 0.0f) {
        // The azimuth must cross the tower's square (corners at +-0.5 cell).
        double lo = 1e9, hi = -1e9;
        for (double oc : {-0.5, 0.5})
          for (double orow : {-0.5, 0.5}) {
            double b = rad_to_deg(std::atan2(dc + oc, -(dr + orow))) - bearing;
            b = std::remainder(b, 360.0);
            lo = std::min(lo, b);
            hi = std::max(hi, b);
          }
        const double off = std::remainder(az - bearing, 360.0);
        EXPECT_GE(off, lo - 1e-9) << "azimuth " << az;
        EXPECT_LE(off, hi + 1e-9) << "azimuth " << az;
      }
    }
    EXPECT_GT(hits, 0);
    // On the exact bearing the checkpoint is the tower's centre.
    const int exact = static_cast<int>(std::lround(std::fmod(bearing + 360.0, 360.0) / 0.1));
    if (std::fabs(exact * 0.1 - std::fmod(bearing + 360.0, 360.0)) < 1e-9) {
      EXPECT_NEAR(run.elevation_deg[exact % s.azimuth_count()], expected, 1e-4);
    }
  }
}

raster::Raster<float> random_city(int size, unsigned seed) {
  auto dsm = test::flat_dsm(size, size, 0.0f);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pos(0, size - 1), extent(1, 6);
  std::uniform_real_distribution<float> height(2.0f, 40.0f);
  for (int b = 0; b < size / 2; ++b) {
    const int r0 = pos(rng), c0 = pos(rng), h = extent(rng), w = extent(rng);
    const float z = height(rng);
    for (int r = r0; r < std::min(size, r0 + h); ++r)
      for (int c = c0; c < std::min(size, c0 + w); ++c) dsm.at(r, c) = z;
  }
  return dsm;
}

TEST_P(SemAnalytic, RotatingTheDsmBy90DegreesShiftsTheMaskBy90Degrees) {
  constexpr int kSize = 64;
  const auto dsm = random_city(kSize, 7);
  auto rotated = test::flat_dsm(kSize, kSize, 0.0f);
  // Clockwise: what was north of a point is now east of it.
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) rotated.at(r, c) = dsm.at(kSize - 1 - c, r);
  const SemSettings s = settings(1.0);
  std::vector<CellIndex> targets, rotated_targets;
  for (int i = 0; i < 40; ++i) {
    const CellIndex t{(i * 13) % kSize, (i * 29 + 5) % kSize};
    targets.push_back(t);
    rotated_targets.push_back({t.col, kSize - 1 - t.row});
  }
  const auto a = test::run_sem(dsm, targets, s, *backend);
  const auto b = test::run_sem(rotated, rotated_targets, s, *backend);
  for (std::size_t t = 0; t < targets.size(); ++t)
    for (int az = 0; az < 360; ++az)
      ASSERT_EQ(a.elevation_deg[t * 360 + az], b.elevation_deg[t * 360 + (az + 90) % 360])
          << "target " << t << " azimuth " << az;
}

TEST_P(SemAnalytic, RaisingTheObserverLowersTheMask) {
  const auto dsm = random_city(64, 11);
  const auto targets = test::all_cells(64, 64);
  SemSettings low = settings(3.0), high = settings(3.0);
  high.observer_height_m = 5.0;
  const auto a = test::run_sem(dsm, targets, low, *backend);
  const auto b = test::run_sem(dsm, targets, high, *backend);
  int strictly_lower = 0;
  for (std::size_t i = 0; i < a.elevation_deg.size(); ++i) {
    ASSERT_LE(b.elevation_deg[i], a.elevation_deg[i]) << "value " << i;
    strictly_lower += b.elevation_deg[i] < a.elevation_deg[i] ? 1 : 0;
  }
  EXPECT_GT(strictly_lower, static_cast<int>(a.elevation_deg.size() / 2));
}

TEST_P(SemAnalytic, MaxDistanceLimitsTheRayAndClearsTheEdgeFlag) {
  auto dsm = test::flat_dsm(101, 101, 0.0f);
  dsm.at(50, 80) = 100.0f;  // 30 m east of the target
  SemSettings s = settings(90.0);
  s.max_distance_m = 20.0;
  auto run = test::run_sem(dsm, {{50, 50}}, s, *backend);
  EXPECT_EQ(run.elevation_deg[1], 0.0f);  // beyond the radius
  for (int a = 0; a < 4; ++a) EXPECT_EQ(run.edge_reached[a], 0);
  s.max_distance_m = 30.0;  // exactly at the tower: included
  run = test::run_sem(dsm, {{50, 50}}, s, *backend);
  EXPECT_NEAR(run.elevation_deg[1], rad_to_deg(std::atan(100.0 / 30.0)), 1e-4);
  s.max_distance_m = 60.0;  // beyond the DSM edge (50 cells)
  run = test::run_sem(dsm, {{50, 50}}, s, *backend);
  for (int a = 0; a < 4; ++a) EXPECT_EQ(run.edge_reached[a], 1);
}

TEST_P(SemAnalytic, NodataNeverBlocksAndIsCounted) {
  auto dsm = test::flat_dsm(41, 41, 0.0f);
  for (int c = 25; c < 30; ++c) dsm.at(20, c) = std::numeric_limits<float>::quiet_NaN();
  dsm.at(20, 35) = 10.0f;
  const auto run = test::run_sem(dsm, {{20, 20}}, settings(90.0), *backend);
  EXPECT_NEAR(run.elevation_deg[1], rad_to_deg(std::atan(10.0 / 15.0)), 1e-4);
  EXPECT_EQ(run.nodata_cells[1], 5u);
  EXPECT_EQ(run.nodata_cells[0], 0u);
}

TEST_P(SemAnalytic, NonSquareCellsUseMetricDistances) {
  // 2 m wide, 1 m high cells: a tower 10 columns east is 20 m away.
  raster::Georef g{41, 41, {0.0, 2.0, 0.0, 1.0}, ""};
  raster::Raster<float> dsm(g, std::nullopt, 0.0f);
  dsm.at(20, 30) = 20.0f;
  dsm.at(10, 20) = 20.0f;  // 10 rows north: 10 m
  const auto run = test::run_sem(dsm, {{20, 20}}, settings(90.0), *backend);
  EXPECT_NEAR(run.elevation_deg[1], 45.0, 1e-4);
  EXPECT_NEAR(run.elevation_deg[0], rad_to_deg(std::atan(2.0)), 1e-4);
}

INSTANTIATE_TEST_SUITE_P(BackendsAndMethods, SemAnalytic,
                         ::testing::Combine(::testing::ValuesIn(test::kernel_backends()),
                                            ::testing::Values(SemMethod::naive,
                                                              SemMethod::pyramid)),
                         [](const auto& param_info) {
                           return std::get<0>(param_info.param) + "_" +
                                  std::string(kernels::to_string(std::get<1>(param_info.param)));
                         });

TEST(SemSettings, RejectsAbsurdValues) {
  SemSettings s;
  s.azimuth_step_deg = 7.0;
  EXPECT_THROW(s.validate(), Error);
  s.azimuth_step_deg = 0.0;
  EXPECT_THROW(s.validate(), Error);
  s.azimuth_step_deg = 1.0;
  s.max_distance_m = -5.0;
  EXPECT_THROW(s.validate(), Error);
  s.max_distance_m = std::nan("");
  EXPECT_THROW(s.validate(), Error);
  s.max_distance_m = 100.0;
  EXPECT_NO_THROW(s.validate());
}

TEST(SemCommon, RoundHalfAwayIsSymmetric) {
  EXPECT_EQ(umbra_round_half_away(2.5), 3.0);
  EXPECT_EQ(umbra_round_half_away(-2.5), -3.0);
  EXPECT_EQ(umbra_round_half_away(0.49), 0.0);
  EXPECT_EQ(umbra_round_half_away(-1.51), -2.0);
}

}  // namespace
}  // namespace umbra

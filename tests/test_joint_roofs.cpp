// The joint roof fit (mapping/joint_roofs): on signals computed from exact prisms, every roof is
// found, a roof behind a taller one included, and each is a maximum of the likelihood evaluated
// here by brute force; a building the footprints do not hold is read as clutter from the voxel
// map rather than as a higher roof; candidate positions inside a footprint weigh nothing; the
// fit is the same at any thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>

#include "core/error.hpp"
#include "kernels/backend.hpp"
#include "mapping/joint_clutter.hpp"
#include "mapping/joint_roofs.hpp"
#include "raster/footprint_geometry.hpp"

namespace umbra::mapping {
namespace {

struct Box {
  double x0, y0, x1, y1, roof;
};

// Two blocks side by side on flat ground: A (20 m) and, 10 m east of it, B (12 m).
const std::vector<Box> kBoxes = {{0, 0, 20, 30, 20.0}, {30, 0, 45, 30, 12.0}};

raster::BuildingSet buildings(const std::vector<Box>& boxes = kBoxes) {
  raster::BuildingSet set;
  set.crs_wkt = "EPSG:3857";
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    raster::Building building;
    building.id.push_back(static_cast<char>('A' + i));
    building.rings = {{{b.x0, b.y0}, {b.x1, b.y0}, {b.x1, b.y1}, {b.x0, b.y1}, {b.x0, b.y0}}};
    set.buildings.push_back(building);
  }
  return set;
}

// Where a horizontal path from (x, y) along (dx, dy) enters the box (slab method); NaN: never.
double entry_distance(const Box& b, double x, double y, double dx, double dy) {
  double t0 = 0, t1 = INFINITY;
  for (const auto& [p, d, lo, hi] :
       {std::tuple{x, dx, b.x0, b.x1}, std::tuple{y, dy, b.y0, b.y1}}) {
    if (std::abs(d) < 1e-12) {
      if (p < lo || p > hi) return NAN;
      continue;
    }
    double a = (lo - p) / d, c = (hi - p) / d;
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a), t1 = std::min(t1, c);
  }
  return t0 <= t1 ? t0 : NAN;
}

const voxel::SensorModel kSensor;

// One epoch per receiver; satellites every 3 degrees of azimuth and 2 of elevation. A signal
// blocked by the boxes (its path enters one below its roof) is received 15 dB below the LOS
// curve, a free one on it.
gnss::MapObservations observations(const std::vector<std::array<double, 2>>& receivers,
                                   const std::vector<Box>& boxes = kBoxes) {
  gnss::MapObservations obs;
  obs.crs_wkt = "EPSG:3857";
  for (std::size_t r = 0; r < receivers.size(); ++r) {
    obs.x.push_back(receivers[r][0]);
    obs.y.push_back(receivers[r][1]);
    obs.z.push_back(0.0);
    obs.convergence_deg.push_back(0.0);
    for (int az = 0; az < 360; az += 3)
      for (int el = 3; el < 88; el += 2) {
        const double a = az * std::numbers::pi / 180, t = std::tan(el * std::numbers::pi / 180);
        bool blocked = false;
        for (const Box& b : boxes) {
          const double d =
              entry_distance(b, receivers[r][0], receivers[r][1], std::sin(a), std::cos(a));
          blocked = blocked || (std::isfinite(d) && d * t < b.roof);
        }
        obs.receiver.push_back(static_cast<std::uint32_t>(r));
        obs.grid_az_deg.push_back(az);
        obs.el_deg.push_back(el);
        obs.tan_el.push_back(t);
        obs.cn0_dbhz.push_back(kSensor.los_cn0_dbhz(el) - (blocked ? 15.0 : 0.0));
        obs.received.push_back(1);
        obs.time.push_back(static_cast<double>(r));
      }
  }
  return obs;
}

const std::vector<std::array<double, 2>> kReceivers = {{-10, 15}, {10, -10}, {10, 40}, {25, 15},
                                                       {55, 15},  {37, -10}, {37, 40}};

// The model's log-likelihood of a set of flat roofs, up to a constant, computed directly: every
// signal whose path enters a box below its roof counts log P(z | blocked) - log P(z | free).
double log_likelihood(const gnss::MapObservations& obs, const std::vector<double>& roofs) {
  double sum = 0;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    const double a = obs.grid_az_deg[i] * std::numbers::pi / 180;
    bool blocked = false;
    for (std::size_t b = 0; b < kBoxes.size(); ++b) {
      const double d =
          entry_distance(kBoxes[b], obs.receiver_x(i), obs.receiver_y(i), std::sin(a), std::cos(a));
      blocked = blocked || (std::isfinite(d) && d * obs.tan_el[i] < roofs[b]);
    }
    if (blocked) sum -= kSensor.log_ratio(obs.cn0_dbhz[i], obs.el_deg[i]);
  }
  return sum;
}

TEST(JointRoofs, FindsEveryRoofAndEachIsAMaximumOfTheLikelihood) {
  const gnss::MapObservations obs = observations(kReceivers);
  const auto backend = kernels::make_cpu_backend();
  JointSettings st;
  st.cell_m = 0;  // one flat roof per footprint: the likelihood below is of those
  const JointFit fit = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  ASSERT_EQ(fit.roofs.size(), 2u);
  EXPECT_EQ(fit.epochs, kReceivers.size());
  EXPECT_EQ(fit.epochs_inside, 0u);
  std::vector<double> roofs;
  for (std::size_t b = 0; b < kBoxes.size(); ++b) {
    EXPECT_NEAR(fit.roofs[b].roof_m, kBoxes[b].roof, 0.5) << b;
    EXPECT_LE(fit.roofs[b].low_m, fit.roofs[b].roof_m);
    EXPECT_GE(fit.roofs[b].high_m, fit.roofs[b].roof_m);
    EXPECT_EQ(fit.depth_m[b], 0.0) << b;  // flat roofs: the prism explains them best
    roofs.push_back(fit.roofs[b].roof_m);
  }
  // Every signal is explained by the boxes: nothing is left to clutter.
  for (const double eps : fit.clutter) EXPECT_EQ(eps, 0.0);
  const double best = log_likelihood(obs, roofs);
  for (std::size_t b = 0; b < kBoxes.size(); ++b)
    for (const double move : {-3.0, -1.0, -0.5, -0.25, 0.25, 0.5, 1.0, 3.0}) {
      std::vector<double> other = roofs;
      other[b] += move;
      EXPECT_LE(log_likelihood(obs, other), best + 1e-6) << b << " " << move;
    }
}

TEST(JointRoofs, ARoofSeenOnlyOverATallerOneIsFound) {
  // B is seen only from the west, over A: every path to it enters A first, so the `first`
  // occluder rule gives it no signal; the joint fit reads it from the paths that clear A.
  const gnss::MapObservations obs = observations({{-10, 15}, {-25, 15}, {-40, 15}, {10, -10}});
  const auto backend = kernels::make_cpu_backend();
  const JointFit fit = fit_joint_roofs(obs, buildings(), SignalSettings{}, {}, *backend);
  EXPECT_NEAR(fit.roofs[0].roof_m, 20.0, 0.5);
  EXPECT_NEAR(fit.roofs[1].roof_m, 12.0, 1.0);
}

TEST(JointRoofs, CellsGiveTheNinetiethPercentileOfARoofOfTwoHeights) {
  // Footprint A's north half is 20 m tall, its south half 10 m; B as before.
  const std::vector<Box> boxes = {
      {0, 15, 20, 30, 20.0}, {0, 0, 20, 15, 10.0}, {30, 0, 45, 30, 12.0}};
  const gnss::MapObservations obs = observations(
      {{-10, 8}, {-10, 22}, {10, -10}, {10, 40}, {25, 8}, {25, 22}, {55, 15}, {37, -10}}, boxes);
  const auto backend = kernels::make_cpu_backend();
  JointSettings st;
  st.cell_m = 3;
  const JointFit cells = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  EXPECT_GT(cells.cells, 60u);  // 7 x 10 cells in A, 5 x 10 in B
  st.cell_m = 0;
  const JointFit prism = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  // The cells' 90th percentile is the tall half's roof; one flat roof lies between the two.
  EXPECT_NEAR(cells.roofs[0].roof_m, 20.0, 1.0);
  EXPECT_LT(prism.roofs[0].roof_m, 19.0);
  EXPECT_GT(prism.roofs[0].roof_m, 10.0);
  EXPECT_NEAR(cells.roofs[1].roof_m, 12.0, 1.0);
}

TEST(JointRoofs, ABuildingTheFootprintsDoNotHoldIsClutterNotRoof) {
  // A (8 m) is the only footprint; U, 40 m tall, stands 5 m east of it. The receivers west of A
  // see U over A: paths that clear A's roof are blocked by U behind it. Most signals that enter
  // no footprint are free (receivers in the open far away), so one clutter share per elevation
  // is small and those signals raise A's roof (to 26 m); the voxel map of the same signals holds
  // U (seen from its other sides too), and the signals under it get their own share.
  const std::vector<Box> truth = {{0, 0, 20, 30, 8.0}, {25, 0, 45, 30, 40.0}};
  const gnss::MapObservations obs = observations({{-30, 0},
                                                  {-30, 8},
                                                  {-30, 15},
                                                  {-30, 22},
                                                  {-30, 30},
                                                  {-50, 15},
                                                  {10, -20},
                                                  {10, 50},
                                                  {55, 15},
                                                  {35, -10},
                                                  {35, 40},
                                                  {-150, -150},
                                                  {-150, 150},
                                                  {150, -150},
                                                  {150, 150}},
                                                 truth);
  const raster::BuildingSet a_only = buildings({truth[0]});
  const auto backend = kernels::make_cpu_backend();
  JointSettings st;
  st.cell_m = 0;
  st.clutter_map = false;
  const JointFit by_elevation = fit_joint_roofs(obs, a_only, SignalSettings{}, st, *backend);
  st.clutter_map = true;
  const JointFit mapped = fit_joint_roofs(obs, a_only, SignalSettings{}, st, *backend);
  EXPECT_GT(by_elevation.roofs[0].roof_m, 12.0);
  EXPECT_NEAR(mapped.roofs[0].roof_m, 8.0, 0.75);
  EXPECT_GT(mapped.signals_under_map, 0u);
  EXPECT_TRUE(by_elevation.clutter_under_map.empty());
  ASSERT_EQ(mapped.clutter_under_map.size(), 18u);
  // Under the map, signals at 20-25 degrees are mostly blocked; clear of it, almost none.
  EXPECT_GT(mapped.clutter_under_map[4], 0.5);
  EXPECT_LT(mapped.clutter[4], 0.1);
}

TEST(JointClutter, APathIsUnderClutterWhereItPassesBelowAnOutsideColumn) {
  // A 100 x 100 m raster of 1 m columns on a floor at -5 m; a 20 m tower at x 60..65, y 40..45;
  // a 30 m column at x 41, y 45, 1 m outside the footprint x 30..40, y 40..50.
  voxel::HeightRaster h;
  h.georef.width = h.georef.height = 100;
  h.georef.transform = {0, 1, 100, 1};
  h.height.assign(100 * 100, -5.0f);
  for (int row = 55; row < 60; ++row)
    for (int col = 60; col < 65; ++col) h.height[row * 100 + col] = 20.0f;
  h.height[54 * 100 + 41] = 30.0f;
  const std::vector<raster::PlanPolygon> footprint = {
      raster::make_plan_polygon({{{30, 40}, {40, 40}, {40, 50}, {30, 50}, {30, 40}}})};
  gnss::MapObservations obs;
  const auto add = [&](double x, double y, double az, double tan_el) {
    obs.x.push_back(x), obs.y.push_back(y), obs.z.push_back(0.0);
    obs.convergence_deg.push_back(0.0);
    obs.receiver.push_back(static_cast<std::uint32_t>(obs.x.size() - 1));
    obs.grid_az_deg.push_back(az);
    obs.tan_el.push_back(tan_el);
    obs.el_deg.push_back(std::atan(tan_el) * 180 / std::numbers::pi);
    obs.cn0_dbhz.push_back(40), obs.received.push_back(1), obs.time.push_back(0);
  };
  add(50.5, 42.5, 90, 0.5);   // east: 5 m up at the tower's wall (x 60), below its 20 m
  add(50.5, 42.5, 90, 3.0);   // east, steep: 28.5 m up there, above it
  add(50.5, 45.5, 270, 0.1);  // west: under the 30 m column at x 41, within 2 m of the footprint
  add(50.5, 42.5, 0, 0.2);    // north: nothing but floor
  add(99.5, 42.5, 90, 0.1);   // east from the raster's edge: leaves it at once
  const std::vector<std::uint8_t> margin2 = paths_under_clutter(obs, h, footprint, 2.0);
  EXPECT_EQ(margin2, (std::vector<std::uint8_t>{1, 0, 0, 0, 0}));
  const std::vector<std::uint8_t> margin0 = paths_under_clutter(obs, h, footprint, 0.0);
  EXPECT_EQ(margin0, (std::vector<std::uint8_t>{1, 0, 1, 0, 0}));
}

TEST(JointRoofs, CandidatePositionsInsideAFootprintWeighNothing) {
  std::vector<std::array<double, 2>> receivers = kReceivers;
  receivers.push_back({3, 15});  // reported inside A, 3 m from its wall
  const gnss::MapObservations obs = observations(receivers);
  const auto backend = kernels::make_cpu_backend();
  JointSettings st;
  JointFit fit = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  EXPECT_EQ(fit.epochs_inside, 1u);  // the reported position only: that epoch is not used
  st.position_sigma_m = 3;
  fit = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  EXPECT_EQ(fit.epochs_inside, 0u);  // some of its candidates stand outside A
  EXPECT_GT(fit.positions_inside, 0u);
  EXPECT_LT(fit.positions_inside, static_cast<std::uint64_t>(st.position_samples) * 2);
  // No candidate is the exact position (the nearest ring is 0.25 sigma out), and an epoch of
  // thousands of signals picks one candidate: the roofs move by up to a couple of metres.
  for (std::size_t b = 0; b < kBoxes.size(); ++b)
    EXPECT_NEAR(fit.roofs[b].roof_m, kBoxes[b].roof, 2.5) << b;
}

TEST(JointRoofs, EachEpochTakesItsRowsOwnSigma) {
  std::vector<std::array<double, 2>> receivers = kReceivers;
  receivers.push_back({3, 15});  // reported inside A, 3 m from its wall: the last epoch
  const gnss::MapObservations obs = observations(receivers);
  const auto backend = kernels::make_cpu_backend();
  JointSettings flag;
  flag.position_sigma_m = 3;
  flag.position_samples = 8;
  const JointFit by_flag = fit_joint_roofs(obs, buildings(), SignalSettings{}, flag, *backend);
  // Every row's own sigma equal to the flag's: the same candidates, the same fit.
  JointSettings own = flag;
  own.position_sigma_m = 0;
  own.row_sigma_h_m.assign(obs.size(), 3.0);
  const JointFit by_rows = fit_joint_roofs(obs, buildings(), SignalSettings{}, own, *backend);
  EXPECT_EQ(by_rows.candidates, 8);
  EXPECT_EQ(by_rows.positions_inside, by_flag.positions_inside);
  for (std::size_t b = 0; b < kBoxes.size(); ++b) {
    EXPECT_EQ(by_rows.roofs[b].roof_m, by_flag.roofs[b].roof_m) << b;
    EXPECT_EQ(by_rows.roofs[b].low_m, by_flag.roofs[b].low_m) << b;
  }
  EXPECT_EQ(by_flag.epochs_inside, 0u);  // some of its candidates stand outside A
  const std::size_t last_epoch_rows = obs.size() / receivers.size();
  const auto last_epoch_sigma = [&](double last, double others) {
    JointSettings st = own;
    std::fill(st.row_sigma_h_m.begin(), st.row_sigma_h_m.end(), others);
    std::fill(st.row_sigma_h_m.end() - static_cast<std::ptrdiff_t>(last_epoch_rows),
              st.row_sigma_h_m.end(), last);
    return fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  };
  // Only the epoch inside A sampled (3 m), the others at their reported positions (outside
  // every footprint): some of its candidates inside A, not all.
  const JointFit alone = last_epoch_sigma(3, 0);
  EXPECT_EQ(alone.epochs_inside, 0u);
  EXPECT_GT(alone.positions_inside, 0u);
  EXPECT_LT(alone.positions_inside, 8u);
  // That epoch at 0 m, the others at 3 m: its 8 candidates all stand where it was reported,
  // inside A, and it is not used; the others' candidates inside are those of the flag's run.
  const JointFit others = last_epoch_sigma(0, 3);
  EXPECT_EQ(others.epochs_inside, 1u);
  EXPECT_EQ(others.positions_inside, 8u + by_flag.positions_inside - alone.positions_inside);
  own.row_sigma_h_m.pop_back();
  EXPECT_THROW(fit_joint_roofs(obs, buildings(), SignalSettings{}, own, *backend), umbra::Error);
}

TEST(JointRoofs, TheSameAtAnyThreadCount) {
  const gnss::MapObservations obs = observations(kReceivers);
  const auto backend = kernels::make_cpu_backend();
  JointSettings st;
  st.position_sigma_m = 2;
  st.position_samples = 8;
  const JointFit many = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  JointFit one;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = fit_joint_roofs(obs, buildings(), SignalSettings{}, st, *backend);
  }
  for (std::size_t b = 0; b < kBoxes.size(); ++b) {
    EXPECT_EQ(many.roofs[b].roof_m, one.roofs[b].roof_m);
    EXPECT_EQ(many.roofs[b].low_m, one.roofs[b].low_m);
    EXPECT_EQ(many.roofs[b].high_m, one.roofs[b].high_m);
  }
}

TEST(JointRoofs, AbsurdSettingsAreRefused) {
  const auto backend = kernels::make_cpu_backend();
  const gnss::MapObservations obs = observations({{-10, 15}});
  JointSettings st;
  st.position_samples = 0;
  EXPECT_THROW(fit_joint_roofs(obs, buildings(), {}, st, *backend), umbra::Error);
  st = {};
  st.roof_depths_m = {3, 1};
  EXPECT_THROW(fit_joint_roofs(obs, buildings(), {}, st, *backend), umbra::Error);
}

}  // namespace
}  // namespace umbra::mapping

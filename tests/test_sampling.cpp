// Sample-size metrics (seed 000 eqs. 3-4), the plan geometry behind them, the logistic fit and
// the sampling study against hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "gnss/dsm_frame.hpp"
#include "raster/footprint_geometry.hpp"
#include "sampling/logistic.hpp"
#include "sampling/metrics.hpp"
#include "sampling/study.hpp"
#include "test_support.hpp"

namespace umbra {
namespace {

raster::PlanPolygon unit_square(double half) {
  return raster::make_plan_polygon({{{-half, -half}, {half, -half}, {half, half}, {-half, half}}});
}

TEST(FootprintGeometry, FirstEntryIntoASquare) {
  const auto sq = unit_square(5);
  // From 20 m south looking north: enters the south wall 15 m away.
  auto hit = raster::first_entry(sq, 0, -20, 0, 1);
  EXPECT_EQ(hit.kind, raster::RayHitKind::enters);
  EXPECT_NEAR(hit.distance_m, 15, 1e-12);
  // The south wall is edge 0 of the ring (-5,-5) -> (5,-5): crossed at its middle, 5 m along.
  EXPECT_EQ(hit.ring, 0u);
  EXPECT_EQ(hit.wall, 0u);
  EXPECT_NEAR(hit.perimeter_m, 5, 1e-12);
  // From the east, looking west at y = 2: the east wall (edge 1, from (5,-5)), 10 + 7 m along.
  hit = raster::first_entry(sq, 30, 2, -1, 0);
  EXPECT_EQ(hit.wall, 1u);
  EXPECT_NEAR(hit.perimeter_m, 17, 1e-12);
  EXPECT_NEAR(hit.distance_m, 25, 1e-12);
  // Looking south: misses.
  EXPECT_EQ(raster::first_entry(sq, 0, -20, 0, -1).kind, raster::RayHitKind::miss);
  // At 45 deg (north-east) from (-10, -20): x = -10 + t/sqrt2, y = -20 + t/sqrt2 reaches y = -5
  // at t = 15 sqrt2, where x = 5: the corner.
  const double s = std::sqrt(0.5);
  hit = raster::first_entry(sq, -10, -20, s, s);
  EXPECT_EQ(hit.kind, raster::RayHitKind::enters);
  EXPECT_NEAR(hit.distance_m, 15 * std::sqrt(2.0), 1e-9);
  // Shifted 0.1 m east, the path x - y = 10.1 passes beside the corner.
  EXPECT_EQ(raster::first_entry(sq, -9.9, -20, s, s).kind, raster::RayHitKind::miss);
  // From inside.
  EXPECT_EQ(raster::first_entry(sq, 1, 1, 0, 1).kind, raster::RayHitKind::inside);
  // Distances.
  EXPECT_NEAR(raster::distance_to(sq, 0, -20), 15, 1e-12);
  EXPECT_NEAR(raster::distance_to(sq, 8, 9), 5, 1e-12);  // to the corner (5, 5): 3-4-5
  EXPECT_EQ(raster::distance_to(sq, 2, 2), 0);
}

TEST(FootprintGeometry, HolesAreOutside) {
  // A courtyard: 20 m square with a 10 m hole; a receiver in the hole is outside the building.
  const auto ring = [](double h) { return raster::Ring{{-h, -h}, {h, -h}, {h, h}, {-h, h}}; };
  const auto courtyard = raster::make_plan_polygon({ring(10), ring(5)});
  EXPECT_FALSE(raster::contains(courtyard, 0, 0));
  const auto hit = raster::first_entry(courtyard, 0, 0, 0, 1);  // north from the yard
  EXPECT_EQ(hit.kind, raster::RayHitKind::enters);
  EXPECT_NEAR(hit.distance_m, 5, 1e-12);
  // The courtyard's own wall: ring 1, its north edge (5,5) -> (-5,5) = edge 2, 25 m along it,
  // after the 80 m of the outer ring.
  EXPECT_EQ(hit.ring, 1u);
  EXPECT_EQ(hit.wall, 2u);
  EXPECT_NEAR(hit.perimeter_m, 80 + 25, 1e-12);
}

TEST(Metrics, WindowAndIntersectionCountsOfAHandList) {
  sampling::FootprintMetrics m;
  sampling::fill_metrics({0.5, 3.0, 15.0, 1.0, 8.0}, m);
  // d:            1  2  4  8  16  inf
  const std::array<std::uint64_t, 6> expected{2, 2, 3, 4, 5, 5};
  EXPECT_EQ(m.intersections, expected);
  ASSERT_TRUE(m.windows[0]);
  EXPECT_EQ(*m.windows[0], 0.5);  // W_1: the nearest
  EXPECT_FALSE(m.windows[1]);     // W_10: only 5 observations
}

// Five observations around a 10 m x 10 m, 10 m high footprint on the central meridian of UTM
// zone 33 (no grid convergence), receivers at ellipsoidal height 0, counted by hand.
TEST(Metrics, FiveObservationsAroundAFootprintMatchTheHandCount) {
  test::TempDir dir;
  const auto path = dir / "building.geojson";
  std::ofstream(path) << R"({"type": "FeatureCollection",
    "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32633"}},
    "features": [{"type": "Feature", "properties": {"height": 10.0},
      "geometry": {"type": "Polygon", "coordinates": [[[499995, 5799995], [500005, 5799995],
        [500005, 5800005], [499995, 5800005], [499995, 5799995]]]}}]})";
  const raster::FootprintSet set = raster::read_footprints(path, {});
  ASSERT_EQ(set.footprints.size(), 1u);
  EXPECT_EQ(set.footprints[0].roof_m, 10.0);
  const gnss::EcefToDsm frame("EPSG:32633", "test");
  const gnss::Vec3 south = frame.to_ecef(500000, 5799975, 0.0);  // 20 m south of the wall
  const gnss::Vec3 inside = frame.to_ecef(500001, 5800001, 0.0);
  const auto obs = [&](gnss::Vec3 rx, double az, double height_at_wall) {
    gnss::Observation o;
    o.receiver = rx;
    o.az_deg = az;
    o.el_deg = rad_to_deg(std::atan(height_at_wall / 20.0));
    return o;
  };
  const std::vector<gnss::Observation> five{
      obs(south, 0, 10.5),   // 0.5 m above the roof: I_1 and up
      obs(south, 0, 13.0),   // 3 m: I_4 and up
      obs(south, 0, 25.0),   // 15 m: I_16, I_inf
      obs(south, 180, 5.0),  // away from the building: not counted
      obs(inside, 0, 5.0),   // made inside the footprint: not counted
  };
  const auto m = sampling::sampling_metrics(five, set, path.string()).front();
  const std::array<std::uint64_t, 6> expected{1, 1, 2, 2, 3, 3};
  EXPECT_EQ(m.intersections, expected);
  EXPECT_EQ(m.receivers_inside, 1u);
  ASSERT_TRUE(m.windows[0]);
  EXPECT_NEAR(*m.windows[0], 0.5, 0.01);  // W_1
  EXPECT_FALSE(m.windows[1]);             // W_10: only 3 intersect
}

TEST(Metrics, FootprintErrorsNameTheFileAndFeature) {
  test::TempDir dir;
  const auto path = dir / "b.geojson";
  std::ofstream(path) << R"({"type": "FeatureCollection",
    "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::32633"}},
    "features": [{"type": "Feature", "properties": {"h": 10.0},
      "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [1, 0], [1, 1], [0, 0]]]}}]})";
  try {
    raster::read_footprints(path, {});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no field \"height\" (the layer has: h)"),
              std::string::npos)
        << e.what();
  }
}

TEST(Logistic, TwoGroupsGiveTheEmpiricalLogitsExactly) {
  // With two distinct x the maximum-likelihood line passes through both empirical log-odds.
  const std::vector<sampling::BinomialRow> rows{{0.0, 30, 100}, {2.0, 10, 100}};
  const auto fit = sampling::fit_logistic(rows);
  const double l0 = std::log(30.0 / 70.0), l2 = std::log(10.0 / 90.0);
  EXPECT_NEAR(fit.intercept, l0, 1e-9);
  EXPECT_NEAR(fit.slope, (l2 - l0) / 2.0, 1e-9);
  // Wald standard errors from the two binomial variances: se(logit) = 1 / sqrt(n p (1 - p)).
  const double v0 = 1.0 / (100 * 0.3 * 0.7), v2 = 1.0 / (100 * 0.1 * 0.9);
  EXPECT_NEAR(fit.intercept_ci[1] - fit.intercept, 1.959963984540054 * std::sqrt(v0), 1e-6);
  EXPECT_NEAR(fit.slope_ci[1] - fit.slope, 1.959963984540054 * std::sqrt(v0 + v2) / 2.0, 1e-6);
  EXPECT_EQ(fit.observations, 200u);
}

TEST(Logistic, DegenerateDataIsRefused) {
  EXPECT_THROW(sampling::fit_logistic(std::vector<sampling::BinomialRow>{{1, 0, 10}, {2, 0, 5}}),
               Error);
  EXPECT_THROW(sampling::fit_logistic(std::vector<sampling::BinomialRow>{{1, 3, 10}, {1, 4, 10}}),
               Error);
}

// One satellite fixed in the sky of the site, for the study's geometry.
class FixedSky final : public gnss::OrbitSource {
 public:
  FixedSky(gnss::Vec3 site, double az_deg, double el_deg) {
    const Eigen::Matrix3d to_enu = gnss::enu_rotation(gnss::geodetic_from_ecef(site));
    const double a = deg_to_rad(az_deg), e = deg_to_rad(el_deg);
    const gnss::Vec3 enu(std::sin(a) * std::cos(e), std::cos(a) * std::cos(e), std::sin(e));
    position_ = site + 2.6e7 * (to_enu.transpose() * enu);
  }
  std::optional<gnss::Vec3> position(const gnss::SatId&, gnss::GpsSeconds) const override {
    return position_;
  }
  std::vector<gnss::SatId> satellites() const override { return {{gnss::System::gps, 1}}; }

 private:
  gnss::Vec3 position_;
};

TEST(SamplingStudy, OneSatelliteDueNorthAt45DegreesGivesTheHandComputedShares) {
  const gnss::Vec3 site = gnss::ecef_from_geodetic({51.5, 0.0, 0.0});
  const FixedSky orbits(site, 0.0, 45.0);
  const gnss::SkyTable sky(orbits, site, 0, 3600, 30);
  sampling::StudySettings s;
  s.observer_epochs = 400000;
  s.antenna_height_m = 0;  // the strips below are for a receiver on the plane
  s.start = 0;
  s.end = 3600;
  const auto r = sampling::run_sampling_study(sky, s);
  ASSERT_EQ(r.observations, s.observer_epochs);  // one path per observer-epoch
  const double area = 100.0 * 100.0 - 10.0 * 10.0;
  // I_inf: observers south of the building within its width, x in [-5, 5], y in [-50, -5].
  const double p_inf = 10.0 * 45.0 / area;
  // At 45 deg the path rises 1 m per metre: within d of the 10 m roof when the wall is
  // 10 - d .. 10 + d metres away: a 10 m x 2d strip.
  const double p1 = 10.0 * 2.0 / area, p8 = 10.0 * 16.0 / area;
  const double n = static_cast<double>(r.observations);
  const auto tolerance = [&](double p) { return 4.0 * std::sqrt(p * (1 - p) / n); };
  EXPECT_NEAR(r.counts[5] / n, p_inf, tolerance(p_inf));
  EXPECT_NEAR(r.counts[0] / n, p1, tolerance(p1));
  EXPECT_NEAR(r.counts[3] / n, p8, tolerance(p8));
  EXPECT_EQ(r.elevation_histogram[44] + r.elevation_histogram[45], r.observations);  // 45 +- ulp
  // The logistic slope is negative: farther observers see the building in fewer directions.
  EXPECT_LT(r.logit.slope, 0);
  // Same seed, same result.
  const auto again = sampling::run_sampling_study(sky, s);
  EXPECT_EQ(again.counts, r.counts);
  EXPECT_EQ(again.logit.slope, r.logit.slope);
}

}  // namespace
}  // namespace umbra

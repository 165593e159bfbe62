// The road-side cuboid model (seed 002): selection edges, the facade geometry, the per-cell
// solver against a brute force, the 3 m rule, cuboid merging, the classifiers, and `umbra
// roadside` end to end on signals ray-traced through known cuboids.
#include <gtest/gtest.h>
#include <ogrsf_frmts.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>

#include "core/angles.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "mapping/roadside_outputs.hpp"
#include "test_support.hpp"

namespace umbra {
namespace {

using mapping::Constraint;
using mapping::RoadSide;

mapping::RoadsideParameters street(double w0 = 20, double h0 = 1.5) {
  mapping::RoadsideParameters p;
  p.road_width_m = w0, p.depth_m = 15, p.antenna_height_m = h0;
  return p;
}

TEST(RoadsideSelection, EdgeAnglesAreSelectedAndTheSideIsTheSatellites) {
  // An east-going road from coordinates: its azimuth is computed, not typed.
  const mapping::Road road({{0.0, 0.0}, {10.0, 0.0}});
  const double a = road.segments()[0].azimuth_deg;
  ASSERT_NEAR(a, 90.0, 1e-12);
  const auto p = street();
  EXPECT_EQ(mapping::select_signal(45.0, 30, a, p), RoadSide::left);    // exactly 45 deg off
  EXPECT_EQ(mapping::select_signal(135.0, 30, a, p), RoadSide::right);  // exactly 45 deg off
  EXPECT_EQ(mapping::select_signal(315.0, 30, a, p), RoadSide::left);
  EXPECT_EQ(mapping::select_signal(225.0, 30, a, p), RoadSide::right);
  EXPECT_EQ(mapping::select_signal(44.99, 30, a, p), RoadSide::left);
  EXPECT_FALSE(mapping::select_signal(45.01, 30, a, p));  // nearer the road's direction
  EXPECT_FALSE(mapping::select_signal(134.99, 30, a, p));
  EXPECT_FALSE(mapping::select_signal(90.0, 60, a, p));  // along the road
  EXPECT_FALSE(mapping::select_signal(270.0, 60, a, p));
  EXPECT_EQ(mapping::select_signal(0.0, 15.0, a, p), RoadSide::left);  // exactly 15 deg
  EXPECT_FALSE(mapping::select_signal(0.0, 14.99, a, p));
  EXPECT_EQ(mapping::select_signal(180.0, 89.0, a, p), RoadSide::right);
}

TEST(RoadsideGeometry, PolylineSegmentsChainageAndPlacement) {
  // East 30 m, then north 40 m.
  const mapping::Road road({{0.0, 0.0}, {30.0, 0.0}, {30.0, 40.0}});
  ASSERT_EQ(road.segments().size(), 2u);
  EXPECT_DOUBLE_EQ(road.length_m(), 70.0);
  EXPECT_DOUBLE_EQ(road.segments()[1].chainage_m, 30.0);
  EXPECT_NEAR(road.segments()[1].azimuth_deg, 0.0, 1e-12);
  auto at = road.place(10, 3);  // 3 m left of the first segment
  ASSERT_TRUE(at);
  EXPECT_EQ(at->segment, 0u);
  EXPECT_NEAR(at->s_m, 10, 1e-12);
  EXPECT_NEAR(at->offset_m, 3, 1e-12);
  at = road.place(32, 25);  // 2 m right of the second
  ASSERT_TRUE(at);
  EXPECT_EQ(at->segment, 1u);
  EXPECT_NEAR(at->s_m, 25, 1e-12);
  EXPECT_NEAR(at->offset_m, -2, 1e-12);
  EXPECT_FALSE(road.place(-5, 0));      // before the first point
  EXPECT_FALSE(road.place(30, 45));     // after the last
  const auto q = road.point(1, 10, 4);  // 4 m left of the northward segment: west of it
  EXPECT_NEAR(q[0], 26, 1e-12);
  EXPECT_NEAR(q[1], 10, 1e-12);
}

TEST(RoadsideGeometry, FacadeHitsByHand) {
  const auto p = street(20, 1.5);
  // Perpendicular, from the centre line: d = W0/2 = 10 m, z = H0 + 10 tan(45) = 11.5.
  auto hit = mapping::facade_hit(30, 0, 0.0, 45.0, 90.0, RoadSide::left, p);
  EXPECT_NEAR(hit.s_m, 30.0, 1e-9);
  EXPECT_NEAR(hit.z_m, 11.5, 1e-9);
  // 45 deg oblique (north-east: ahead and left of an east-going car): d = 10 / sin 45, and
  // 10 m further along; north-west is 10 m back, south-east 10 m ahead on the right.
  hit = mapping::facade_hit(30, 0, 45.0, 30.0, 90.0, RoadSide::left, p);
  EXPECT_NEAR(hit.s_m, 40.0, 1e-9);
  EXPECT_NEAR(hit.z_m, 1.5 + 10 * std::sqrt(2.0) * std::tan(deg_to_rad(30)), 1e-9);
  EXPECT_NEAR(mapping::facade_hit(30, 0, 315.0, 30.0, 90.0, RoadSide::left, p).s_m, 20.0, 1e-9);
  hit = mapping::facade_hit(30, 0, 135.0, 30.0, 90.0, RoadSide::right, p);
  EXPECT_NEAR(hit.s_m, 40.0, 1e-9);
  // A receiver 4 m left of the centre: 6 m to the left facade, 14 m to the right one.
  EXPECT_NEAR(mapping::facade_hit(0, 4, 0.0, 45.0, 90.0, RoadSide::left, p).z_m, 7.5, 1e-9);
  EXPECT_NEAR(mapping::facade_hit(0, 4, 180.0, 45.0, 90.0, RoadSide::right, p).z_m, 15.5, 1e-9);
  // Beyond the road edge it is clamped to the edge: distance 0.
  EXPECT_NEAR(mapping::facade_hit(0, 12, 0.0, 45.0, 90.0, RoadSide::left, p).z_m, 1.5, 1e-9);
}

TEST(RoadsideSolver, HandBuiltConstraintSetsHaveTheirKnownOptimum) {
  // LOS above 12, blocked up to 10: every height in [10, 12) satisfies all; the lowest is 10.
  std::vector<Constraint> c{{12, false}, {15, false}, {20, false},
                            {5, true},   {8, true},   {10, true}};
  auto h = mapping::solve_cell(c, 3.0);
  EXPECT_DOUBLE_EQ(h.height_m, 10.0);
  EXPECT_EQ(h.violations, 0u);
  EXPECT_EQ(h.constraints, 6u);
  // One stray blocked at 14: 10 (violates it) and 14 (violates LOS 12) tie; the lower wins.
  c.push_back({14, true});
  h = mapping::solve_cell(c, 3.0);
  EXPECT_DOUBLE_EQ(h.height_m, 10.0);
  EXPECT_EQ(h.violations, 1u);
  // Two more blocked above 12 outweigh the one LOS below them: 14, violating only LOS 12.
  c.push_back({13, true});
  h = mapping::solve_cell(c, 3.0);
  EXPECT_DOUBLE_EQ(h.height_m, 14.0);
  EXPECT_EQ(h.violations, 1u);
  // Only LOS: no building, nothing violated.
  h = mapping::solve_cell(std::vector<Constraint>{{4, false}, {9, false}}, 3.0);
  EXPECT_DOUBLE_EQ(h.height_m, 0.0);
  EXPECT_EQ(h.violations, 0u);
  // No constraint: unknown.
  EXPECT_TRUE(std::isnan(mapping::solve_cell({}, 3.0).height_m));
}

TEST(RoadsideSolver, TheThreeMetreRuleMeansNoBuilding) {
  // The optimum is 2.5 m (both blocked satisfied): below 3 m, so no building, and the
  // violations reported are those of height 0.
  const std::vector<Constraint> c{{2.0, true}, {2.5, true}, {20, false}};
  const auto h = mapping::solve_cell(c, 3.0);
  EXPECT_DOUBLE_EQ(h.height_m, 0.0);
  EXPECT_EQ(h.violations, 2u);
  EXPECT_DOUBLE_EQ(mapping::solve_cell(c, 2.0).height_m, 2.5);
  const std::vector<Constraint> tall{{3.0, true}, {20, false}};
  EXPECT_DOUBLE_EQ(mapping::solve_cell(tall, 3.0).height_m, 3.0);  // exactly 3 m is a building
}

TEST(RoadsideSolver, MatchesABruteForceOverAFineHeightGrid) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> z(1.5, 40);
  std::bernoulli_distribution blocked(0.4);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<Constraint> c(1 + trial % 25);
    for (auto& k : c) k = {std::round(z(gen) * 4) / 4, blocked(gen)};  // ties on purpose
    const auto h = mapping::solve_cell(c, 0.0);
    std::uint32_t best = ~0u;
    double best_h = 0;
    for (int i = 0; i <= 40 * 400; ++i) {  // every 2.5 mm from 0 to 40 m
      const double H = i / 400.0;
      const std::uint32_t v = mapping::violations_at(c, H);
      if (v < best) best = v, best_h = H;
    }
    ASSERT_EQ(h.violations, best) << "trial " << trial;
    ASSERT_EQ(mapping::violations_at(c, h.height_m), best);
    ASSERT_NEAR(h.height_m, best_h, 1e-9) << "trial " << trial;  // the lowest optimum
  }
}

TEST(RoadsideSolver, CuboidsMergeSimilarNeighbours) {
  mapping::SideProfile prof;
  prof.length_m = 9.5, prof.cell_m = 1;
  for (double v : {10.0, 10.5, 11.0, 0.0, 20.0, 20.0, 25.0, double(NAN), 8.0, 8.0})
    prof.cells.push_back({v, 0, 3});
  const auto p = street();
  const std::vector<mapping::SideProfile> profiles{prof};
  const auto cuboids = mapping::merge_cuboids(profiles, p);
  ASSERT_EQ(cuboids.size(), 4u);
  EXPECT_DOUBLE_EQ(cuboids[0].s_start_m, 0);
  EXPECT_DOUBLE_EQ(cuboids[0].s_end_m, 3);
  EXPECT_DOUBLE_EQ(cuboids[0].height_m, 10.5);  // the median
  EXPECT_EQ(cuboids[0].constraints, 9u);
  EXPECT_DOUBLE_EQ(cuboids[1].height_m, 20);  // 25 is more than 2 m from 20
  EXPECT_DOUBLE_EQ(cuboids[2].height_m, 25);
  EXPECT_DOUBLE_EQ(cuboids[3].s_start_m, 8);
  EXPECT_DOUBLE_EQ(cuboids[3].s_end_m, 9.5);  // the last cell ends with the segment
}

gnss::Observation row(double t, int prn, double cn0, bool received = true) {
  gnss::Observation o;
  o.time = t, o.sat = {gnss::System::gps, prn}, o.cn0_dbhz = cn0, o.received = received;
  return o;
}

TEST(RoadsideClasses, ThresholdFlagAndDiscriminatorRules) {
  using mapping::SignalClass;
  const std::vector<gnss::Observation> rows{row(0, 1, 29.9), row(0, 2, 30.0), row(0, 3, NAN, false),
                                            row(0, 4, NAN)};
  const auto c = mapping::classify_by_cn0(rows, 30.0);
  EXPECT_EQ(c[0], SignalClass::nlos);
  EXPECT_EQ(c[1], SignalClass::los);
  EXPECT_EQ(c[2], SignalClass::blocked);
  EXPECT_FALSE(c[3]);  // received without a C/N0
  const std::vector<std::string> flags{"1", "no", "", ""};
  const auto f = mapping::classify_by_flag(rows, flags, "t.csv");
  EXPECT_EQ(f[0], SignalClass::nlos);
  EXPECT_EQ(f[1], SignalClass::los);
  EXPECT_EQ(f[2], SignalClass::blocked);
  EXPECT_FALSE(f[3]);
  EXPECT_THROW(mapping::classify_by_flag(rows, std::vector<std::string>{"maybe", "", "", ""}, "t"),
               Error);
  EXPECT_EQ(mapping::signal_class_from_label("diffracted", "x"), SignalClass::los);
  EXPECT_EQ(mapping::signal_class_from_label("bs", "x"), SignalClass::blocked);
  EXPECT_THROW(mapping::signal_class_from_label("multipath", "x"), Error);

  // G01 at 10 Hz for 2 s: 6 abnormal outputs in the first 1 s window (> N = 5: NLOS), exactly
  // 5 in the second (not more than N: LOS). G02 never abnormal; one epoch of it not received.
  std::vector<gnss::Observation> track;
  std::vector<std::string> d;
  for (int k = 0; k < 20; ++k) {
    track.push_back(row(100 + 0.1 * k, 1, 35));
    const bool abnormal = k < 10 ? k < 6 : k < 15;
    d.push_back(abnormal ? "-0.3" : "0.02");
    track.push_back(row(100 + 0.1 * k, 2, 40, k != 7));
    d.push_back(k != 7 ? "-0.05" : "");
  }
  const mapping::DiscriminatorRule rule{0.1, 5, 1.0};
  const auto v = mapping::classify_by_discriminator(track, d, {}, rule, "t.csv");
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(v[2 * k], k < 10 ? SignalClass::nlos : SignalClass::los) << k;
    EXPECT_EQ(v[2 * k + 1], k == 7 ? SignalClass::blocked : SignalClass::los) << k;
  }
}

// ---- end to end ---------------------------------------------------------------------------

// Cuboids along an east-going road at northing 5e6 on UTM 33N's central meridian (no grid
// convergence): left (north) 12 m for s in [0, 50), 20 m for [50, 100); right 8 m throughout;
// W0 20 m, W1 15 m; ground at 98.5 m, the antenna 1.5 m above it.
constexpr double kX0 = 499950, kY0 = 5000000, kGround = 98.5;
struct Box {
  double x0, x1, y0, y1, h;
};
const Box kBoxes[] = {{kX0, kX0 + 50, kY0 + 10, kY0 + 25, 12},
                      {kX0 + 50, kX0 + 100, kY0 + 10, kY0 + 25, 20},
                      {kX0, kX0 + 100, kY0 - 25, kY0 - 10, 8}};

// Ray-traced in 3D (every 2 cm of horizontal travel), independent of the facade formula.
bool blocked_by_boxes(double x, double y, double az_deg, double el_deg) {
  const double ux = std::sin(deg_to_rad(az_deg)), uy = std::cos(deg_to_rad(az_deg));
  const double rise = std::tan(deg_to_rad(el_deg));
  for (double t = 0; t < 80; t += 0.02) {
    const double px = x + t * ux, py = y + t * uy, pz = 1.5 + t * rise;
    for (const Box& b : kBoxes)
      if (px >= b.x0 && px < b.x1 && py >= b.y0 && py < b.y1 && pz < b.h) return true;
  }
  return false;
}

class RoadsideCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    std::ofstream out(*dir_ / "obs.csv");
    out << "# receiver_crs=EPSG:32633\n"
           "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_e,rx_n,rx_h,received,state\n";
    int n = 0;
    for (double x = kX0; x < kX0 + 100; x += 4)
      for (int az = 0; az < 360; az += 5)
        for (int el = 15; el <= 80; ++el, ++n) {
          const bool blocked = blocked_by_boxes(x, kY0, az, el);
          out << fmt::format("2000,{:.2f},G{:02d},{},{},{},{:.3f},{:.3f},{:.3f},{},{}\n",
                             1000 + 0.01 * n, 1 + n % 32, az, el, blocked ? "" : "40", x, kY0,
                             kGround + 1.5, blocked ? 0 : 1, blocked ? "blocked" : "los");
        }
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string road() { return fmt::format("{},{},{},{}", kX0, kY0, kX0 + 100, kY0); }
  static test::TempDir* dir_;
};
test::TempDir* RoadsideCli::dir_ = nullptr;

TEST_F(RoadsideCli, RecoversKnownCuboidsAndWritesEveryProduct) {
  const auto& d = *dir_;
  const auto r =
      test::run_umbra("-q roadside " + (d / "obs.csv").string() + " --road " + road() +
                      " --crs EPSG:32633 --road-width 20 --depth 15 --antenna-height 1.5 -o " +
                      (d / "c.geojson").string() + " --profile " + (d / "p.csv").string() +
                      " --cityjson " + (d / "c.city.json").string() + " --obj " +
                      (d / "c.obj").string() + " --plot " + (d / "p.png").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_GT(summary["used"].get<int>(), 10000);
  EXPECT_EQ(summary["receivers_on_road"].get<int>(), 25);

  std::ifstream profile(d / "p.csv");
  std::string line;
  std::getline(profile, line);
  EXPECT_EQ(line, "side,s_m,height_m,violations,constraints");
  int checked = 0;
  while (std::getline(profile, line)) {
    const auto f = csv::split_line(line);
    ASSERT_EQ(f.size(), 5u);
    const double s = *csv::to_number(f[1]);
    double truth = NAN;
    if (f[0] == "left" && s > 10 && s < 35) truth = 12;
    if (f[0] == "left" && s > 60 && s < 90) truth = 20;
    if (f[0] == "right" && s > 10 && s < 90) truth = 8;
    if (std::isnan(truth)) continue;
    ASSERT_FALSE(f[2].empty()) << line;
    const double h = *csv::to_number(f[2]);
    // The lowest height no signal contradicts: below the roof by at most the sampling's step.
    EXPECT_LE(h, truth + 1e-6) << line;
    EXPECT_GE(h, truth - 1.0) << line;
    EXPECT_EQ(f[3], "0") << line;
    ++checked;
  }
  EXPECT_EQ(checked, 25 + 30 + 80);

  test::TempDir unused;  // GDAL reads the cuboids back
  GDALAllRegister();
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(GDALOpenEx(
      (d / "c.geojson").c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  ASSERT_TRUE(ds);
  OGRLayer* layer = ds->GetLayer(0);
  const int cuboids = static_cast<int>(layer->GetFeatureCount());
  EXPECT_GE(cuboids, 3);
  bool found_20 = false;
  for (auto& feature : *layer) {
    const double h = feature->GetFieldAsDouble("height_m");
    const double length = feature->GetFieldAsDouble("length_m");
    const auto* polygon = feature->GetGeometryRef()->toPolygon();
    EXPECT_NEAR(polygon->get_Area(), length * 15, 1e-3);  // W1 deep
    if (std::string(feature->GetFieldAsString("side")) == "left" && length >= 30 &&
        std::abs(h - 20) < 1.0)
      found_20 = true;
  }
  EXPECT_TRUE(found_20);

  std::ifstream city(d / "c.city.json");
  const auto cj = nlohmann::json::parse(city);
  EXPECT_EQ(cj["version"], "2.0");
  EXPECT_EQ(cj["metadata"]["referenceSystem"], "https://www.opengis.net/def/crs/EPSG/0/32633");
  EXPECT_EQ(static_cast<int>(cj["CityObjects"].size()), cuboids);
  EXPECT_EQ(static_cast<int>(cj["vertices"].size()), 8 * cuboids);
  // The lowest vertex is the ground the receivers stand on (98.5 m).
  EXPECT_NEAR(cj["transform"]["translate"][2].get<double>(), 98.0, 1e-9);
  std::ifstream obj(d / "c.obj");
  int faces = 0;
  while (std::getline(obj, line)) faces += line.rfind("f ", 0) == 0;
  EXPECT_EQ(faces, 6 * cuboids);
  EXPECT_GT(std::filesystem::file_size(d / "p.png"), 1000u);
}

TEST_F(RoadsideCli, BadInputIsRefusedWithOneLineAndNoOutput) {
  const auto& d = *dir_;
  const std::string obs = (d / "obs.csv").string(), out = (d / "bad.geojson").string();
  const std::string base = " --road-width 20 --depth 15 --antenna-height 1.5 -o " + out;
  auto r = test::run_umbra("-q roadside " + obs + " --road " + road() + base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("need --crs"), std::string::npos) << r.err;
  // The road somewhere else: no receiver on it.
  r = test::run_umbra("-q roadside " + obs + " --road 0,0,100,0 --crs EPSG:32633" + base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no receiver within"), std::string::npos) << r.err;
  // A road file of two lines.
  {
    std::ofstream f(d / "two.geojson");
    f << R"({"type":"FeatureCollection","features":[)"
         R"({"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[0,0],[1,1]]}},)"
         R"({"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[2,2],[3,3]]}}]})";
  }
  r = test::run_umbra("-q roadside " + obs + " --road " + (d / "two.geojson").string() + base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("two.geojson: more than one line feature"), std::string::npos) << r.err;
  // No class column, an unknown class, a bad --classify, an absurd width.
  {
    std::ofstream f(d / "noclass.csv");
    f << "# receiver_crs=EPSG:32633\n"
         "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_e,rx_n,rx_h\n"
         "2000,1.0,G01,0,45,40,499960,5000000,100\n";
    std::ofstream g(d / "oddclass.csv");
    g << "# receiver_crs=EPSG:32633\n"
         "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_e,rx_n,rx_h,state\n"
         "2000,1.0,G01,0,45,40,499960,5000000,100,los\n"
         "2000,1.0,G02,0,50,40,499960,5000000,100,multipath\n";
  }
  r = test::run_umbra("-q roadside " + (d / "noclass.csv").string() + " --road " + road() +
                      " --crs EPSG:32633" + base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no 'state' class column"), std::string::npos) << r.err;
  r = test::run_umbra("-q roadside " + (d / "oddclass.csv").string() + " --road " + road() +
                      " --crs EPSG:32633" + base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("oddclass.csv: data row 2: class 'multipath'"), std::string::npos) << r.err;
  r = test::run_umbra("-q roadside " + obs + " --road " + road() + " --crs EPSG:32633" + base +
                      " --classify snr:30");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--classify 'snr:30'"), std::string::npos) << r.err;
  r = test::run_umbra("-q roadside " + obs + " --road " + road() +
                      " --crs EPSG:32633 --road-width 0 --depth 15 --antenna-height 1.5 -o " + out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--road-width"), std::string::npos) << r.err;
  r = test::run_umbra("-q roadside " + obs + " --road " + road() +
                      " --crs EPSG:32633 --road-width nan --depth 15 --antenna-height 1.5 -o " +
                      out);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST_F(RoadsideCli, AGeographicRoadFileIsPlacedInItsUtmZone) {
  // The same road as a GeoJSON LineString in WGS 84 (RFC 7946): its UTM zone is 33N, the
  // observations' frame, so the profile is the two-point road's.
  const auto& d = *dir_;
  OGRSpatialReference utm, wgs;
  utm.importFromEPSG(32633);
  wgs.importFromEPSG(4326);
  utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  wgs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&utm, &wgs));
  double x[2] = {kX0, kX0 + 100}, y[2] = {kY0, kY0};
  ASSERT_TRUE(t->Transform(2, x, y));
  {
    std::ofstream f(d / "road.geojson");
    f << fmt::format(
        R"({{"type":"FeatureCollection","features":[{{"type":"Feature","properties":{{}},)"
        R"("geometry":{{"type":"LineString","coordinates":[[{:.10f},{:.10f}],[{:.10f},{:.10f}]]}}}}]}})",
        x[0], y[0], x[1], y[1]);
  }
  const std::string common =
      (d / "obs.csv").string() + " --road-width 20 --depth 15 --antenna-height 1.5 --profile ";
  auto r = test::run_umbra("-q roadside " + common + (d / "geo.csv").string() + " --road " +
                           (d / "road.geojson").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q roadside " + common + (d / "two.csv").string() + " --road " + road() +
                      " --crs EPSG:32633");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream a(d / "geo.csv"), b(d / "two.csv");
  std::string la, lb;
  int rows = 0, same = 0;
  std::string first_difference;
  while (std::getline(a, la) && std::getline(b, lb)) {
    ++rows, same += la == lb;
    if (la != lb && first_difference.empty()) first_difference = la + " vs " + lb;
  }
  EXPECT_EQ(rows, 201);
  EXPECT_GE(same, rows - 2) << first_difference;  // the round trip moves the line by micrometres
}

TEST_F(RoadsideCli, CnoThresholdClassesMatchTheStates) {
  // The table's C/N0 is 40 where LOS and missing where blocked: cn0:30 gives the same model.
  const auto& d = *dir_;
  const std::string common = (d / "obs.csv").string() + " --road " + road() +
                             " --crs EPSG:32633 --road-width 20 --depth 15 --antenna-height 1.5";
  ASSERT_EQ(
      test::run_umbra("-q roadside " + common + " --profile " + (d / "a.csv").string()).exit_code,
      0);
  const auto r = test::run_umbra("-q roadside " + common + " --classify cn0:30 --profile " +
                                 (d / "b.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream a(d / "a.csv"), b(d / "b.csv");
  const std::string ta((std::istreambuf_iterator<char>(a)), {}),
      tb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(ta, tb);
}

}  // namespace
}  // namespace umbra

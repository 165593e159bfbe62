// Shadow matching (seed 001): the boundary bytes, the per-epoch score against a hand-computed
// value, and end to end on the Gothenburg DSM: with noise-free simulated signals the candidate
// at the true position scores best; bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "core/csv.hpp"
#include "positioning/building_boundaries.hpp"
#include "positioning/shadow_matching.hpp"
#include "raster/gdal_io.hpp"
#include "test_support.hpp"
#include "tests/test_backends.hpp"

namespace umbra {
namespace {

using positioning::EpochSignal;
using positioning::ShadowSettings;

TEST(ShadowBoundary, OneBytePerAzimuthInHalfDegrees) {
  // The SEM cube's byte: rounded up (never under-predicts blockage).
  EXPECT_EQ(positioning::quantise_elevation(0.24), 1);
  EXPECT_EQ(positioning::quantise_elevation(0.5), 1);
  EXPECT_EQ(positioning::quantise_elevation(45.1), 91);
  EXPECT_EQ(positioning::quantise_elevation(-3), 0);
  EXPECT_EQ(positioning::quantise_elevation(95), 180);
  EXPECT_DOUBLE_EQ(positioning::boundary_elevation_deg(61), 30.5);
}

TEST(ShadowScore, EpochLogLikelihoodByHand) {
  std::vector<std::uint8_t> boundary(360, 40);  // 20 degrees all round
  boundary[90] = 100;                           // 50 degrees due east
  ShadowSettings s;                             // ramp 20..35 dB-Hz -> 0.1..0.9, missing 0.05
  const std::vector<EpochSignal> sigs = {
      {10, 30, 35, true},     // above the boundary, strong: log 0.9
      {200, 15, NAN, false},  // below, missing: log(1 - 0.05)
      {90, 40, 27.5, true},   // east, under the 50 degree wall, p = 0.5: log 0.5
      {300, 5, 40, true},     // under the 10 degree cut-off: left out
  };
  const double expected = std::log(0.9) + std::log(0.95) + std::log(0.5);
  EXPECT_NEAR(positioning::epoch_log_likelihood(boundary.data(), 360, 1.0, sigs, s), expected,
              1e-12);
  s.score = positioning::ShadowScore::binary;  // threshold 30: strong = visible
  const double binary = std::log(0.9) + std::log(0.95) + std::log(1 - 0.1);
  EXPECT_NEAR(positioning::epoch_log_likelihood(boundary.data(), 360, 1.0, sigs, s), binary, 1e-12);
}

std::vector<std::string> split(const std::string& line) { return csv::split_line(line); }

// receiver -> the fields of its last row.
std::map<std::string, std::vector<std::string>> last_rows(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::vector<std::string>> out;
  while (std::getline(in, line)) {
    auto f = split(line);
    out[f[0]] = f;
  }
  return out;
}

const std::string kNav =
    (test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx").string();
const std::string kDsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();
const std::string kDem = (test::data_dir() / "gothenburg/DEM_KRbig.tif").string();

TEST(CliShadowmatch, TruePositionScoresBestOnNoiseFreeSignals) {
  test::TempDir dir;
  // Street cells of the Gothenburg DSM (cell centres), 60 m from the edges.
  std::ofstream(dir / "pts.csv") << "id,x,y\na,147770.5,6398729.5\nb,147870.5,6398679.5\n";
  std::ofstream(dir / "exact.json")
      << R"({"position_sigma_open_m": 0, "position_sigma_canyon_m": 0, "diffraction_max_deg": 0,
            "nlos_probability": 0, "cn0_noise_sigma_db": 0})";
  auto r = test::run_umbra("-q simulate " + kDsm + " --nav " + kNav + " --static " +
                           (dir / "pts.csv").string() +
                           " --time 2016-06-06T11:00:00 --until 2016-06-06T11:20:00 --rate 30"
                           " --config " +
                           (dir / "exact.json").string() + " -o " + (dir / "sim.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Binary score at 20 dB-Hz: every received signal is LOS here, every blocked one missing. The
  // expected score at the truth from the simulator's own mask (mask_deg, an independent SEM
  // lookup) at the boundaries' 0.5-degree steps: log 0.9 / log 0.95 for a match, log 0.1 /
  // log 0.05 for a mismatch (a satellite less than 0.5 degrees above the mask).
  std::map<std::string, double> expected, all_matched;
  std::map<std::string, int> mismatches;
  {
    std::ifstream sim(dir / "sim.csv");
    std::string line;
    std::getline(sim, line);
    std::map<std::string, std::size_t> col;
    std::vector<std::string> f = split(line);
    for (std::size_t k = 0; k < f.size(); ++k) col[f[k]] = k;
    while (std::getline(sim, line)) {
      f = split(line);
      const double el = std::stod(f[col["el_deg"]]);
      if (el < 10) continue;
      const double mask = std::ceil(std::stod(f[col["mask_deg"]]) * 2) / 2;
      const bool received = !f[col["cn0_dbhz"]].empty(), visible = el > mask;
      const std::string& id = f[col["receiver"]];
      all_matched[id] += std::log(received ? 0.9 : 0.95);
      if (visible == received) {
        expected[id] += std::log(received ? 0.9 : 0.95);
      } else {
        expected[id] += std::log(received ? 0.1 : 0.05);
        ++mismatches[id];
      }
    }
  }
  const std::string flags =
      " --dtm " + kDem + " --motion static --score binary --binary-threshold 20 --estimate argmax";
  // --search 1: the one candidate at the (exact) fix, i.e. the truth.
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (dir / "sim.csv").string() + flags +
                      " --search 1 -o " + (dir / "truth.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (dir / "sim.csv").string() + flags +
                      " --likelihood " + (dir / "l.tif").string() + " -o " +
                      (dir / "track.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto truth = last_rows(dir / "truth.csv"), best = last_rows(dir / "track.csv");
  const std::map<std::string, std::pair<double, double>> where = {{"a", {147770.5, 6398729.5}},
                                                                  {"b", {147870.5, 6398679.5}}};
  for (const auto& [id, xy] : where) {
    SCOPED_TRACE(id);
    ASSERT_TRUE(truth.count(id) && best.count(id));
    EXPECT_EQ(truth.at(id)[9], "1");  // one candidate
    EXPECT_NEAR(std::stod(truth.at(id)[6]), expected[id], 2e-3);
    const double best_score = std::stod(best.at(id)[6]);
    // Nothing beats explaining every signal; the truth loses at most its edge mismatches.
    EXPECT_LE(best_score, all_matched[id] + 1e-3);
    EXPECT_GE(best_score, expected[id] - 1e-3);
    EXPECT_LE(best_score - expected[id], mismatches[id] * std::log(19.0) + 2e-3);
    if (mismatches[id] == 0) {
      EXPECT_NEAR(best_score, expected[id], 1e-3);  // the truth is best
    }
    EXPECT_LT(
        std::hypot(std::stod(best.at(id)[3]) - xy.first, std::stod(best.at(id)[4]) - xy.second),
        2.0);
    EXPECT_GT(std::stoi(best.at(id)[9]), 1000);  // candidates in the 100 m square
  }
  EXPECT_EQ(mismatches["b"], 0) << "the sky of b has no satellite at a mask edge: the check above "
                                   "is the strict one";
  const auto l = raster::RasterSource::open(dir / "l.tif", raster::GridCheck::any).read_all();
  double mass = 0;
  for (float v : l.data)
    if (std::isfinite(v)) mass += v;
  EXPECT_NEAR(mass, 1.0, 1e-4);  // a posterior over the candidates
  std::ifstream track(dir / "track.csv");
  std::string header;
  std::getline(track, header);
  EXPECT_EQ(header.rfind("receiver,gps_week,tow_s,x,y,z,score", 0), 0u) << header;
  int rows = 0;
  for (std::string line; std::getline(track, line);) ++rows;
  EXPECT_EQ(rows, 2 * 41);  // two receivers, 20 min every 30 s

  // Footprints instead of the DTM: their cells are never candidates (fewer than with no rule).
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (dir / "sim.csv").string() +
                      " --footprints " + (test::data_dir() / "gothenburg/buildings.shp").string() +
                      " -o " + (dir / "fp.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (dir / "sim.csv").string() + " -o " +
                      (dir / "none.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("roofs are not excluded"), std::string::npos) << r.err;
  const auto with_fp = last_rows(dir / "fp.csv"), without = last_rows(dir / "none.csv");
  EXPECT_LT(std::stoi(with_fp.at("a")[9]), std::stoi(without.at("a")[9]));
  // Every node of the 100 m square (100 or 101 a side: the fix is a millimetre off the centre).
  EXPECT_GE(std::stoi(without.at("a")[9]), 100 * 100);
  EXPECT_LE(std::stoi(without.at("a")[9]), 101 * 101);

  // Refusals: a fix off the DSM, absurd flags.
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (dir / "sim.csv").string() + " --grid 0");
  EXPECT_NE(r.exit_code, 0);
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (dir / "sim.csv").string() +
                      " --score fuzzy");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--score 'fuzzy' is unknown"), std::string::npos) << r.err;
  // A DSM 2 km away from every fix: no candidate anywhere near them.
  test::write_test_geotiff(dir / "elsewhere.tif", test::flat_dsm(60, 60, 5.0f));
  r = test::run_umbra("-q shadowmatch " + (dir / "elsewhere.tif").string() + " " +
                      (dir / "sim.csv").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("no candidate position"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("receiver a"), std::string::npos) << r.err;
}

TEST(CliShadowmatchParity, VulkanBoundariesGiveTheCpuTrack) {
  // The boundaries come from the SEM kernel: on lavapipe (or a GPU) the same bytes, so the same
  // track to the last digit. A build without Vulkan skips this test (never passes it).
  std::unique_ptr<kernels::Backend> vulkan;
  UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, "vulkan");
  vulkan.reset();
  test::TempDir dir;
  std::ofstream(dir / "pts.csv") << "id,x,y\na,147770.5,6398729.5\n";
  auto r = test::run_umbra("-q simulate " + kDsm + " --nav " + kNav + " --static " +
                           (dir / "pts.csv").string() +
                           " --time 2016-06-06T11:00:00 --until 2016-06-06T11:05:00 --rate 30"
                           " -o " +
                           (dir / "sim.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string common = " shadowmatch " + kDsm + " " + (dir / "sim.csv").string() + " --dtm " +
                             kDem + " --search 40 -o ";
  r = test::run_umbra("-q --backend cpu" + common + (dir / "cpu.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q --backend vulkan" + common + (dir / "vk.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream a(dir / "cpu.csv"), b(dir / "vk.csv");
  std::stringstream sa, sb;
  sa << a.rdbuf();
  sb << b.rdbuf();
  EXPECT_GT(sa.str().size(), 200u);
  EXPECT_EQ(sa.str(), sb.str());
}

}  // namespace
}  // namespace umbra

// umbra simulate and umbra sampling from the command line: outputs, JSON keys, errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "gnss/dsm_frame.hpp"
#include "raster/gdal_io.hpp"
#include "test_support.hpp"

namespace umbra {
namespace {

const std::string kNav =
    (test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx").string();
const std::string kDsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();

std::size_t count_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::size_t n = 0;
  std::string line;
  while (std::getline(in, line)) ++n;
  return n;
}

// Splits a CSV line at commas (the tables here have no quoted fields).
std::vector<std::string> fields(const std::string& line) {
  std::vector<std::string> f(1);
  for (char c : line) {
    if (c == ',')
      f.emplace_back();
    else
      f.back().push_back(c);
  }
  return f;
}

// Each row's rx_sigma_h_m is the sigma its reported position was drawn with: open sigma plus
// (canyon - open) times the share of its epoch's signals that are not LOS (docs/simulate.md),
// computed here from the table's own state column; rx_sigma_v_m the vertical sigma.
TEST(CliSimulate, TheTableCarriesEachReportedPositionsSigma) {
  test::TempDir dir;
  std::ofstream(dir / "pts.csv") << "id,x,y\nstreet,147830.5,6398690.5\nyard,147800.5,6398650.5\n";
  std::ofstream(dir / "s.json") << R"({"position_sigma_open_m": 1, "position_sigma_canyon_m": 5,)"
                                << R"( "position_sigma_vertical_m": 0.5})";
  const auto r = test::run_umbra(
      "-q simulate " + kDsm + " --nav " + kNav + " --static " + (dir / "pts.csv").string() +
      " --config " + (dir / "s.json").string() +
      " --time 2016-06-06T11:00:00 --until 2016-06-06T11:00:30 -o " + (dir / "sim.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir / "sim.csv");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = fields(line);
  const auto at = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  // Per epoch (receiver and time): its rows' states and the sigma they carry.
  struct Epoch {
    int rows = 0, not_los = 0;
    std::set<std::string> sigma_h, sigma_v;
  };
  std::map<std::pair<std::string, std::string>, Epoch> epochs;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = fields(line);
    Epoch& e = epochs[{f[at("receiver")], f[at("tow_s")]}];
    ++e.rows;
    e.not_los += f[at("state")] != "los";
    e.sigma_h.insert(f[at("rx_sigma_h_m")]);
    e.sigma_v.insert(f[at("rx_sigma_v_m")]);
  }
  ASSERT_GE(epochs.size(), 40u);
  int mixed = 0;
  for (const auto& [key, e] : epochs) {
    ASSERT_EQ(e.sigma_h.size(), 1u) << key.first << " " << key.second;
    EXPECT_NEAR(std::stod(*e.sigma_h.begin()), 1 + 4.0 * e.not_los / e.rows, 5e-4)
        << key.first << " " << key.second;
    EXPECT_EQ(e.sigma_v, std::set<std::string>{"0.500"});
    mixed += e.not_los > 0 && e.not_los < e.rows;
  }
  EXPECT_GT(mixed, 0);  // some epochs between open and canyon
}

TEST(CliSimulate, StaticReceiversWriteTheTableWithTruth) {
  test::TempDir dir;
  // Cell centres: the table's millimetre ECEF would move a point on a cell boundary across it.
  std::ofstream(dir / "pts.csv") << "id,x,y\nstreet,147830.5,6398690.5\nyard,147800.5,6398650.5\n";
  // Exact reported positions, so that `umbra visibility` sees the true receivers.
  std::ofstream(dir / "exact.json")
      << R"({"position_sigma_open_m": 0, "position_sigma_canyon_m": 0})";
  const auto r =
      test::run_umbra("-q simulate " + kDsm + " --nav " + kNav + " --static " +
                      (dir / "pts.csv").string() + " --config " + (dir / "exact.json").string() +
                      " --time 2016-06-06T11:00:00 --until 2016-06-06T11:01:00 -o " +
                      (dir / "sim.csv").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["epochs"], 122);
  EXPECT_EQ(j["sem_cells"], 2);
  std::ifstream in(dir / "sim.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,state,true_x,true_y,true_z,"
            "mask_deg,receiver,rx_sigma_h_m,rx_sigma_v_m");
  EXPECT_EQ(count_lines(dir / "sim.csv"), 1 + j["observations"].get<std::size_t>());
  // The table feeds `umbra visibility`, whose predictions (an independent path: ECEF back to
  // the DSM, its own SEMs) agree with the simulated states row by row.
  const auto v = test::run_umbra("-q visibility " + kDsm + " " + (dir / "sim.csv").string() +
                                 " --observer-height 1.5 -o " + (dir / "vis.csv").string());
  ASSERT_EQ(v.exit_code, 0) << v.err;
  std::ifstream sim_in(dir / "sim.csv"), vis_in(dir / "vis.csv");
  std::string s_line, v_line;
  std::getline(sim_in, s_line);
  std::getline(vis_in, v_line);
  std::size_t rows = 0, los = 0;
  while (std::getline(sim_in, s_line) && std::getline(vis_in, v_line)) {
    const auto s = fields(s_line), p = fields(v_line);
    ASSERT_EQ(s[2], p[2]);  // same satellite, same order
    EXPECT_EQ(s[9] == "los", p[9] == "los") << s_line << " | " << v_line;
    los += s[9] == "los";
    ++rows;
  }
  EXPECT_EQ(rows, j["observations"].get<std::size_t>());
  EXPECT_GT(los, 0u);
  EXPECT_LT(los, rows);
}

TEST(CliSimulate, BadConfigIsOneLineAndLeavesNoOutput) {
  test::TempDir dir;
  std::ofstream(dir / "pts.csv") << "x,y\n147830,6398690\n";
  std::ofstream(dir / "bad.json") << R"({"nlos_probability": 2})";
  const auto out = dir / "sim.csv";
  const auto r = test::run_umbra("simulate " + kDsm + " --nav " + kNav + " --static " +
                                 (dir / "pts.csv").string() + " --config " +
                                 (dir / "bad.json").string() + " -o " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bad.json: nlos_probability = 2 must be within [0, 1]"), std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // Receivers must be chosen once.
  const auto none = test::run_umbra("simulate " + kDsm + " --nav " + kNav + " -o " + out.string());
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.err.find("one of --static"), std::string::npos) << none.err;
}

TEST(CliSimulate, FootprintsAreBurntOntoAFlatGround) {
  test::TempDir dir;
  // A 20 m x 20 m, 30 m high block at the central meridian of EPSG:3007; a receiver 5 m south.
  std::ofstream(dir / "b.geojson") << R"({"type": "FeatureCollection",
    "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3007"}},
    "features": [{"type": "Feature", "properties": {"height": 30},
      "geometry": {"type": "Polygon", "coordinates": [[[149990, 6399990], [150010, 6399990],
        [150010, 6400010], [149990, 6400010], [149990, 6399990]]]}}]})";
  std::ofstream(dir / "pts.csv") << "x,y\n150000.5,6399984.5\n";
  const auto r = test::run_umbra("-q simulate --footprints " + (dir / "b.geojson").string() +
                                 " --footprint-dsm " + (dir / "dsm.tif").string() + " --nav " +
                                 kNav + " --static " + (dir / "pts.csv").string() +
                                 " --time 2016-06-06T11:00:00 --until 2016-06-06T11:00:10 -o " +
                                 (dir / "s.csv").string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["states"]["los"].get<int>(), 0);
  EXPECT_GT(j["states"]["blocked"].get<int>() + j["states"]["nlos"].get<int>(), 0);
  // The burnt DSM: 30 m on the 20 x 20 cells whose centres the footprint covers, 0 elsewhere.
  const auto burnt =
      raster::RasterSource::open(dir / "dsm.tif", raster::GridCheck::metric_north_up);
  const auto heights = burnt.read_all();
  const auto& bt = burnt.georef().transform;
  std::size_t roof_cells = 0;
  for (std::int64_t row = 0; row < heights.height(); ++row)
    for (std::int64_t col = 0; col < heights.width(); ++col) {
      const double x = bt.col_centre_x(col), y = bt.row_centre_y(row);
      const bool inside = x > 149990 && x < 150010 && y > 6399990 && y < 6400010;
      ASSERT_EQ(heights.at(row, col), inside ? 30.0f : 0.0f) << row << "," << col;
      roof_cells += inside;
    }
  EXPECT_EQ(roof_cells, 400u);
  // The sample-size metrics of the same footprint on that table.
  const auto m = test::run_umbra("-q sampling metrics " + (dir / "s.csv").string() + " " +
                                 (dir / "b.geojson").string() + " --json");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const auto metrics = nlohmann::json::parse(m.out);
  ASSERT_EQ(metrics.size(), 1u);
  EXPECT_GT(metrics[0]["I_inf"].get<int>(), 0);
  EXPECT_LE(metrics[0]["I_1"].get<int>(), metrics[0]["I_inf"].get<int>());
}

TEST(CliSimulate, StreetReceiversStandWhereTheDsmMeetsTheTerrain) {
  test::TempDir dir;
  const std::string dem = (test::data_dir() / "gothenburg/DEM_KRbig.tif").string();
  const auto r = test::run_umbra(
      "-q simulate " + kDsm + " --nav " + kNav +
      " --random 300 --box 147700,6398560,147930,6398780 --street " + dem +
      " --time 2016-06-06T11:00:00 --until 2016-06-06T12:00:00 -o " + (dir / "r.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto dsm = raster::RasterSource::open(kDsm, raster::GridCheck::metric_north_up);
  const auto ground = raster::RasterSource::open(dem, raster::GridCheck::metric_north_up);
  const auto d = dsm.read_all(), t = ground.read_all();
  const gnss::EcefToDsm frame(dsm);
  std::ifstream in(dir / "r.csv");
  std::string line;
  std::getline(in, line);
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    const auto f = fields(line);
    const gnss::Vec3 local =
        frame.from_ecef({std::stod(f[10]), std::stod(f[11]), std::stod(f[12])});
    const CellIndex c = dsm.georef().transform.cell_at(local.x(), local.y());
    EXPECT_LT(d.at(c.row, c.col) - t.at(c.row, c.col), 0.5f) << line;
    EXPECT_NEAR(local.z(), d.at(c.row, c.col) + 1.5, 0.01) << line;  // antenna 1.5 m up
    ++rows;
  }
  EXPECT_GT(rows, 300u * 5);
  // A terrain model on another grid is refused.
  const auto bad = test::run_umbra("simulate " + kDsm + " --nav " + kNav +
                                   " --random 3 --box 147700,6398560,147930,6398780 --street " +
                                   (test::data_dir() / "athens/DSM.tif").string() + " -o " +
                                   (dir / "x.csv").string());
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("must share the DSM's grid"), std::string::npos) << bad.err;
}

TEST(CliSampling, StudyRunsWithNoArgumentsBeyondNAndPrintsTheDocumentedKeys) {
  test::TempDir dir;
  const auto r =
      test::run_umbra("-q sampling study --n 20000 --json --out-dir " + (dir / "s").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"share_I_inf", "share_I_8", "share_I_1", "logit_intercept", "logit_slope",
                          "logit_intercept_ci95", "logit_slope_ci95", "n", "nav"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["n"], 20000);
  // The issue's targets against the paper (Table 3: 7.0, 3.8, 0.4 %; eq. 6 slope -0.846): the
  // shares within a factor of 1.5, the slope within 30 %.
  const auto within = [](double v, double paper, double factor) {
    return v >= paper / factor && v <= paper * factor;
  };
  EXPECT_TRUE(within(j["share_I_inf"].get<double>(), 0.070, 1.5)) << j["share_I_inf"];
  EXPECT_TRUE(within(j["share_I_8"].get<double>(), 0.038, 1.5)) << j["share_I_8"];
  EXPECT_TRUE(within(j["share_I_1"].get<double>(), 0.004, 1.5)) << j["share_I_1"];
  EXPECT_NEAR(j["logit_slope"].get<double>(), -0.846, 0.3 * 0.846);
  const auto ci = j["logit_slope_ci95"];
  EXPECT_LT(ci[0].get<double>(), j["logit_slope"].get<double>());
  EXPECT_GT(ci[1].get<double>(), j["logit_slope"].get<double>());
  for (const char* f : {"probability_vs_distance.png", "probability_vs_distance.csv",
                        "elevation_histogram.png", "elevation_histogram.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / "s" / f)) << f;
  const auto bad = test::run_umbra("sampling study --n 0");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--n must be"), std::string::npos) << bad.err;
  const auto site = test::run_umbra("sampling study --site 1,2,3");
  EXPECT_NE(site.exit_code, 0);
  EXPECT_NE(site.err.find("--site '1,2,3': expected X,Y"), std::string::npos) << site.err;
}

}  // namespace
}  // namespace umbra

// umbra heights from the command line, end to end: a day of simulated signals around one 18 m
// block (umbra simulate --footprints, exact positions, no diffraction), then every method, the
// CSV columns the issue names, --id-field, --geojson, --cityjson, --plots, --seed; bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "test_support.hpp"

namespace umbra {
namespace {

const std::string kNav =
    (test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx").string();

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// method -> fields of its row.
std::map<std::string, std::vector<std::string>> rows(const std::filesystem::path& csv,
                                                     std::string& header) {
  std::ifstream in(csv);
  std::getline(in, header);
  std::map<std::string, std::vector<std::string>> out;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f(1);
    for (const char c : line) {
      if (c == ',')
        f.emplace_back();
      else
        f.back().push_back(c);
    }
    out[f[1]] = f;
  }
  return out;
}

class CliHeights : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    // A 20 m x 30 m block, 18 m tall, on flat ground at 0 m; six receivers 10 m from its walls.
    std::ofstream(*dir_ / "b.geojson") << R"({"type": "FeatureCollection",
      "crs": {"type": "name", "properties": {"name": "urn:ogc:def:crs:EPSG::3007"}},
      "features": [{"type": "Feature", "properties": {"name": "B1", "height": 18},
        "geometry": {"type": "Polygon", "coordinates": [[[149990, 6399985], [150010, 6399985],
          [150010, 6400015], [149990, 6400015], [149990, 6399985]]]}}]})";
    std::ofstream(*dir_ / "pts.csv") << "x,y\n150000,6399975\n150000,6400025\n149980,6400000\n"
                                        "150020,6400000\n149982,6399977\n150018,6400023\n";
    std::ofstream(*dir_ / "exact.json")
        << R"({"position_sigma_open_m": 0, "position_sigma_canyon_m": 0, "diffraction_max_deg": 0})";
    const auto r = test::run_umbra(
        "-q simulate --footprints " + (*dir_ / "b.geojson").string() + " --nav " + kNav +
        " --static " + (*dir_ / "pts.csv").string() +
        " --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 --rate 120 --config " +
        (*dir_ / "exact.json").string() + " -o " + (*dir_ / "sim.csv").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static test::TempDir* dir_;
};
test::TempDir* CliHeights::dir_ = nullptr;

TEST_F(CliHeights, EveryMethodFindsTheBlocksRoofAndWritesEveryOutput) {
  const test::TempDir& d = *dir_;
  const auto r = test::run_umbra(
      "-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
      " --method all -o " + (d / "h.csv").string() + " --id-field name --impute 10 --seed 3" +
      " --bootstrap 8 --geojson " + (d / "h.geojson").string() + " --cityjson " +
      (d / "h.city.json").string() + " --plots " + (d / "plots").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string header;
  const auto by_method = rows(d / "h.csv", header);
  EXPECT_EQ(header, "id,method,height_m,low_m,high_m,signals,i8,iinf,roof_m,ground_m,reference_m");
  ASSERT_EQ(by_method.size(), 6u);
  // The DSM's wall stands at the centre of the first roof cell, half a metre inside the
  // footprint, so a path reaching the footprint's edge must be ~0.5 tan(el) m lower to clear it:
  // the estimates sit a little below 18 m.
  for (const std::string m : {"edge", "4pl_inflection", "lowess", "spline"}) {
    ASSERT_TRUE(by_method.count(m)) << m;
    const auto& f = by_method.at(m);
    EXPECT_EQ(f[0], "B1");
    const double h = std::stod(f[2]), lo = std::stod(f[3]), hi = std::stod(f[4]);
    EXPECT_NEAR(h, 17.0, 1.0) << m;
    EXPECT_LE(lo, hi) << m;
    EXPECT_LT(hi - lo, 3.0) << m;
    const auto signals = std::stoull(f[5]), i8 = std::stoull(f[6]), iinf = std::stoull(f[7]);
    EXPECT_GT(signals, 5000u);
    EXPECT_EQ(signals, iinf);  // one footprint: every crossing is a first crossing
    EXPECT_GT(i8, 0u);
    EXPECT_LT(i8, signals);
    EXPECT_EQ(f[9], "");  // no --dtm, no 3D ground: height_m is the roof elevation
  }
  // 4PL's corrected height lies below its inflection (c - 1.5 / b).
  EXPECT_LT(std::stod(by_method.at("4pl")[2]), std::stod(by_method.at("4pl_inflection")[2]));
  // GeoJSON: the input's fields kept, height_m of the first method (edge).
  const auto g = nlohmann::json::parse(slurp(d / "h.geojson"));
  ASSERT_EQ(g["features"].size(), 1u);
  const auto& p = g["features"][0]["properties"];
  EXPECT_EQ(p["name"], "B1");
  EXPECT_EQ(p["height"], 18);
  EXPECT_NEAR(p["height_m"].get<double>(), std::stod(by_method.at("edge")[2]), 0.006);
  // CityJSON 2.0 LOD1: the schema's required members; one Solid from 0 m to the edge height.
  const auto c = nlohmann::json::parse(slurp(d / "h.city.json"));
  EXPECT_EQ(c["type"], "CityJSON");
  EXPECT_EQ(c["version"], "2.0");
  ASSERT_TRUE(c.contains("transform") && c.contains("vertices") && c.contains("CityObjects"));
  EXPECT_EQ(c["metadata"]["referenceSystem"], "https://www.opengis.net/def/crs/EPSG/0/3007");
  ASSERT_TRUE(c["CityObjects"].contains("B1"));
  const auto& solid = c["CityObjects"]["B1"]["geometry"][0];
  EXPECT_EQ(solid["type"], "Solid");
  EXPECT_EQ(solid["boundaries"][0].size(), 6u);  // 4 walls, floor, roof
  EXPECT_EQ(c["vertices"].size(), 8u);
  double top = -1;
  for (const auto& v : c["vertices"]) top = std::max(top, v[2].get<double>() * 0.001);
  EXPECT_NEAR(top, std::stod(by_method.at("edge")[2]), 0.006);
  for (const char* f : {"B1_composite.png", "B1_composite.tif", "B1_curves.png"})
    EXPECT_TRUE(std::filesystem::is_regular_file(d / "plots" / f)) << f;
}

TEST_F(CliHeights, TheSameSeedGivesTheSameRangesAtAnyThreadCount) {
  const test::TempDir& d = *dir_;
  const std::string common = " heights " + (d / "sim.csv").string() + " " +
                             (d / "b.geojson").string() + " --method spline,lowess --seed 5 -o ";
  ASSERT_EQ(test::run_umbra("-q --threads 1" + common + (d / "t1.csv").string()).exit_code, 0);
  ASSERT_EQ(test::run_umbra("-q --threads 2" + common + (d / "t2.csv").string()).exit_code, 0);
  EXPECT_EQ(slurp(d / "t1.csv"), slurp(d / "t2.csv"));
  EXPECT_NE(slurp(d / "t1.csv").find(",spline,"), std::string::npos);
}

// The voxel baseline is umbra voxel's per-footprint reading of a noisy-or map over the
// footprints' box: the box widened by --voxel-margin, from 5 m below the receivers (1.5 m) to
// --max-rise (100 m) above them. From six street points the map cannot see the roof's middle
// (no ray from them passes low over it), so, as seed 000's Table 1 finds for its Bayes-rule
// baseline, the roof comes out above the truth (the voxel map's hull), never below it.
TEST_F(CliHeights, TheVoxelBaselineIsUmbraVoxelsReadingOfTheFootprint) {
  const test::TempDir& d = *dir_;
  // umbra voxel's footprint reading (height_m, low, high) of the box up to `top`.
  const auto umbra_voxel_reading = [&](const std::string& top) {
    const auto out = d / ("fh" + top + ".geojson");
    const auto run = test::run_umbra(
        "-q voxel " + (d / "sim.csv").string() + " --bounds 149980,6399975,-3.5,150020,6400025," +
        top + " --crs EPSG:3007 --origin auto --footprints " + (d / "b.geojson").string() +
        " --footprint-heights " + out.string());
    EXPECT_EQ(run.exit_code, 0) << run.err;
    const auto p = nlohmann::json::parse(slurp(out))["features"][0]["properties"];
    return std::vector<double>{p["height_m"].get<double>(), p["height_low_m"].get<double>(),
                               p["height_high_m"].get<double>()};
  };
  auto r = test::run_umbra(
      "-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
      " --method voxel,spline --voxel-margin 10 --id-field name -o " + (d / "v.csv").string() +
      " --geojson " + (d / "v.geojson").string() + " --plots " + (d / "vplots").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // With the voxel baseline first, the figures still show the footprint's signals.
  EXPECT_TRUE(std::filesystem::is_regular_file(d / "vplots" / "B1_composite.png"));
  std::string header;
  const auto by_method = rows(d / "v.csv", header);
  ASSERT_EQ(by_method.size(), 2u);
  const auto& v = by_method.at("voxel");
  const std::vector<double> full = umbra_voxel_reading("101.5");
  for (std::size_t k = 0; k < 3; ++k) EXPECT_NEAR(std::stod(v[2 + k]), full[k], 0.006) << k;
  EXPECT_GE(std::stod(v[2]), 18.0);
  // --voxel-top lowers the box's top (here to 40 m above the receivers).
  r = test::run_umbra("-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
                      " --method voxel --voxel-margin 10 --voxel-top 40 -o " +
                      (d / "top.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(std::stod(rows(d / "top.csv", header).at("voxel")[2]), umbra_voxel_reading("41.5")[0],
              0.006);
  EXPECT_EQ(v[5], v[7]);                       // signals: every path that enters the footprint
  EXPECT_EQ(v[7], by_method.at("spline")[7]);  // the same crossings as the other methods
  // The first method fills --geojson.
  const auto g = nlohmann::json::parse(slurp(d / "v.geojson"));
  EXPECT_NEAR(g["features"][0]["properties"]["height_m"].get<double>(), std::stod(v[2]), 0.006);
  // The map built on a Vulkan device gives the same CSV, byte for byte.
  if (test::run_umbra("devices --json").exit_code != 0) return;  // no Vulkan here
  r = test::run_umbra(
      "-q --backend vulkan heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
      " --method voxel,spline --voxel-margin 10 --id-field name -o " + (d / "vk.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(d / "vk.csv"), slurp(d / "v.csv"));
}

TEST_F(CliHeights, TheJointFitFindsTheBlockAndVulkanGivesTheSameBytes) {
  const test::TempDir& d = *dir_;
  const std::string args =
      "heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
      " --method joint,spline --id-field name --geojson " + (d / "j.geojson").string() + " -o ";
  auto r = test::run_umbra("-q " + args + (d / "j.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string header;
  const auto by_method = rows(d / "j.csv", header);
  ASSERT_EQ(by_method.size(), 2u);
  const auto& j = by_method.at("joint");
  // The 90th percentile of the roofs of the block's 3 m cells.
  const double h = std::stod(j[2]), lo = std::stod(j[3]), hi = std::stod(j[4]);
  EXPECT_NEAR(h, 18.0, 0.5);
  EXPECT_LE(lo, h);
  EXPECT_GE(hi, h);
  EXPECT_LT(hi - lo, 1.5);  // exact signals: a narrow likelihood interval
  EXPECT_EQ(j[5], j[7]);    // signals: every path that enters the footprint
  EXPECT_EQ(j[7], by_method.at("spline")[7]);
  const auto g = nlohmann::json::parse(slurp(d / "j.geojson"));
  EXPECT_NEAR(g["features"][0]["properties"]["height_m"].get<double>(), h, 0.006);
  // One flat roof for the footprint: where paths start to clear the DSM's wall, which stands
  // half a cell inside the footprint (see above).
  r = test::run_umbra("-q " + args + (d / "jp.csv").string() + " --joint-cell 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(std::stod(rows(d / "jp.csv", header).at("joint")[2]), 17.5, 0.5);
  // With a position sigma every epoch is a mixture of candidate positions; the block is still
  // found.
  r = test::run_umbra("-q " + args + (d / "js.csv").string() + " --position-sigma 1");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(std::stod(rows(d / "js.csv", header).at("joint")[2]), 18.0, 1.0);
  // --position-sigma table: each epoch's sigma from its rx_sigma_h_m. The same table with 1 m
  // in that column gives the bytes of --position-sigma 1; without the column it is refused.
  {
    std::ifstream in(d / "sim.csv");
    std::ofstream one(d / "sim1.csv"), none(d / "sim_nosigma.csv");
    std::string line;
    for (bool header_line = true; std::getline(in, line); header_line = false) {
      const std::size_t last = line.rfind(","), cut = line.rfind(",", last - 1);
      none << line.substr(0, cut) << "\n";
      one << (header_line ? line : line.substr(0, cut) + ",1.000" + line.substr(last)) << "\n";
    }
  }
  const std::string joint_args =
      " " + (d / "b.geojson").string() +
      " --method joint,spline --id-field name --position-sigma table -o ";
  r = test::run_umbra("-q heights " + (d / "sim1.csv").string() + joint_args +
                      (d / "jt.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(d / "jt.csv"), slurp(d / "js.csv"));
  r = test::run_umbra("-q heights " + (d / "sim_nosigma.csv").string() + joint_args +
                      (d / "jn.csv").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("sim_nosigma.csv: --position-sigma table needs an rx_sigma_h_m column"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(d / "jn.csv"));
  // Clutter by elevation only (no voxel map): nothing but the block here, the same roof.
  r = test::run_umbra("-q " + args + (d / "je.csv").string() + " --clutter elevation");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NEAR(std::stod(rows(d / "je.csv", header).at("joint")[2]), 18.0, 0.5);
  if (test::run_umbra("devices --json").exit_code != 0) return;  // no Vulkan here
  r = test::run_umbra("-q --backend vulkan " + args + (d / "jk.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(d / "jk.csv"), slurp(d / "j.csv"));
}

TEST_F(CliHeights, BadInputIsOneLineAndLeavesNoOutput) {
  const test::TempDir& d = *dir_;
  const auto out = d / "bad.csv";
  auto r = test::run_umbra("heights " + (d / "sim.csv").string() + " " +
                           (d / "b.geojson").string() + " --method sobel -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--method 'sobel' is unknown"), std::string::npos) << r.err;
  r = test::run_umbra("heights " + (d / "sim.csv").string() + " " +
                      (test::data_dir() / "cityjson/DH_01_subs.city.json").string() + " -o " +
                      out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("names no CRS"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  // A DTM in another CRS than the footprints' frame: refused before any work.
  r = test::run_umbra("-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
                      " --dtm " + (test::data_dir() / "delft/dtm_0p5m.tif").string() + " -o " +
                      out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("the DTM is in EPSG:28992, the footprints are placed in EPSG:3007"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = test::run_umbra("-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
                      " --method voxel --voxel-resolution 0 -o " + out.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--voxel-resolution"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = test::run_umbra("-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
                      " --method joint --roof-depths 4,2 -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--roof-depths must ascend"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  r = test::run_umbra("-q heights " + (d / "sim.csv").string() + " " + (d / "b.geojson").string() +
                      " --method joint --clutter trees -o " + out.string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("--clutter 'trees' is unknown (map, elevation)"), std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace umbra

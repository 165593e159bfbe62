// Map tiles (seed 001, Section 4): the 12-bit terrain round trip within the stated error, the
// paper's ~60 kB per km², a query that returns exactly the azimuths asked for, shadow matching
// from tiles identical to matching from the DSM, and damaged files refused.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/csv.hpp"
#include "raster/gdal_io.hpp"
#include "test_support.hpp"

namespace umbra {
namespace {

const std::string kDsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();
const std::string kDem = (test::data_dir() / "gothenburg/DEM_KRbig.tif").string();
const std::string kNav =
    (test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx").string();

std::vector<std::string> split(const std::string& line) { return csv::split_line(line); }

class CliTiles : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    const auto r = test::run_umbra("-q tiles pack " + kDsm + " --dtm " + kDem + " -o " +
                                   (*dir_ / "g.umt").string() + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    pack_ = new nlohmann::json(nlohmann::json::parse(r.out));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete pack_;
  }
  static test::TempDir* dir_;
  static nlohmann::json* pack_;
};
test::TempDir* CliTiles::dir_ = nullptr;
nlohmann::json* CliTiles::pack_ = nullptr;

TEST_F(CliTiles, TerrainRoundTripsWithinHalfAStep) {
  const auto& t = (*pack_)["terrain"];
  // 5 m cells, 12 bits each (1.5 bytes) + a 4-byte origin per 100 m tile: 60.4 kB per km².
  EXPECT_EQ(t["cells"], 9 * 400);
  EXPECT_EQ(t["raw_bytes"], 9 * (4 + 600));
  EXPECT_NEAR(t["raw_bytes_per_km2"].get<double>(), 60400.0, 1e-6);
  EXPECT_LE(t["max_error_m"].get<double>(), 0.05 + 1e-4);
  auto r = test::run_umbra("-q tiles unpack " + (*dir_ / "g.umt").string() + " --terrain " +
                           (*dir_ / "t.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto terrain =
      raster::RasterSource::open(*dir_ / "t.tif", raster::GridCheck::any).read_all();
  const auto dem = raster::RasterSource::open(kDem, raster::GridCheck::any).read_all();
  ASSERT_EQ(terrain.width(), 60);
  // The 1 m DEM's cells averaged over each 5 m cell, here, against the decoded tiles.
  int checked = 0;
  for (std::int64_t r5 = 0; r5 < terrain.height(); ++r5)
    for (std::int64_t c5 = 0; c5 < terrain.width(); ++c5) {
      double sum = 0;
      int n = 0;
      for (std::int64_t row = r5 * 5; row < r5 * 5 + 5 && row < dem.height(); ++row)
        for (std::int64_t c = c5 * 5; c < c5 * 5 + 5 && c < dem.width(); ++c) {
          const float v = dem.data[static_cast<std::size_t>(row * dem.width() + c)];
          if (std::isfinite(v)) sum += v, ++n;
        }
      const float decoded = terrain.data[static_cast<std::size_t>(r5 * terrain.width() + c5)];
      if (n == 0) {
        EXPECT_TRUE(std::isnan(decoded)) << r5 << "," << c5;
        continue;
      }
      EXPECT_NEAR(decoded, sum / n, 0.05 + 1e-4) << r5 << "," << c5;
      ++checked;
    }
  EXPECT_GT(checked, 2000);
}

TEST_F(CliTiles, QueryReturnsExactlyTheAzimuthsAsked) {
  const std::string csv = (*dir_ / "q.csv").string();
  auto r = test::run_umbra("-q tiles query " + (*dir_ / "g.umt").string() +
                           " --centre 147820,6398680 --search 40 --azimuths 12.4,97,97.2,359.8 "
                           "--json -o " +
                           csv);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q tiles unpack " + (*dir_ / "g.umt").string() + " --boundaries " +
                      (*dir_ / "b.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto b = raster::RasterSource::open(*dir_ / "b.tif", raster::GridCheck::any);
  std::map<int, raster::Raster<float>> band;
  for (int az : {12, 97, 0}) band[az] = b.read_all(az + 1);
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  // 12.4 -> 12, 97 and 97.2 -> 97 (once), 359.8 -> 0.
  EXPECT_EQ(line, "x,y,ground_m,el_12,el_97,el_0");
  int rows = 0;
  while (std::getline(in, line)) {
    const auto f = split(line);
    ASSERT_EQ(f.size(), 6u);
    const double x = std::stod(f[0]), y = std::stod(f[1]);
    EXPECT_LE(std::abs(x - 147820), 20.0);
    EXPECT_LE(std::abs(y - 6398680), 20.0);
    const auto cell = b.georef().transform.cell_at(x, y);
    int k = 3;
    for (int az : {12, 97, 0}) {
      const float v =
          band[az].data[static_cast<std::size_t>(cell.row * b.georef().width + cell.col)];
      EXPECT_DOUBLE_EQ(std::stod(f[static_cast<std::size_t>(k++)]), v * 0.5) << line;
    }
    ++rows;
  }
  EXPECT_GT(rows, 100);
}

TEST_F(CliTiles, ShadowMatchingFromTilesEqualsFromTheDsm) {
  std::ofstream(*dir_ / "pts.csv") << "id,x,y\na,147770.5,6398729.5\nb,147845.5,6398704.5\n";
  auto r = test::run_umbra("-q simulate " + kDsm + " --nav " + kNav + " --static " +
                           (*dir_ / "pts.csv").string() +
                           " --time 2016-06-06T11:00:00 --until 2016-06-06T11:10:00 --rate 20 "
                           "--seed 2 -o " +
                           (*dir_ / "sim.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const std::string motion : {"static", "moving"}) {
    SCOPED_TRACE(motion);
    r = test::run_umbra("-q shadowmatch " + (*dir_ / "g.umt").string() + " " +
                        (*dir_ / "sim.csv").string() + " --motion " + motion + " -o " +
                        (*dir_ / "from_tiles.csv").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = test::run_umbra("-q shadowmatch " + kDsm + " " + (*dir_ / "sim.csv").string() + " --dtm " +
                        kDem + " --motion " + motion + " -o " + (*dir_ / "from_dsm.csv").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::ifstream a(*dir_ / "from_tiles.csv"), d(*dir_ / "from_dsm.csv");
    std::string la, ld;
    int rows = 0;
    while (std::getline(a, la)) {
      ASSERT_TRUE(std::getline(d, ld));
      auto fa = split(la), fd = split(ld);
      ASSERT_EQ(fa.size(), fd.size());
      // z is the terrain tile's height + antenna from tiles, the DSM's from the DSM.
      fa[5] = fd[5] = "";
      EXPECT_EQ(fa, fd) << la << "\n" << ld;
      ++rows;
    }
    EXPECT_FALSE(std::getline(d, ld));
    EXPECT_EQ(rows, 1 + 2 * 31);
  }
  // From a bulk SEM cube of the same DSM: the same bytes as computing them, the same track.
  r = test::run_umbra("-q sem " + kDsm + " --all --observer-height 1.5 --max-distance 500 -o " +
                      (*dir_ / "cube.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q shadowmatch " + kDsm + " " + (*dir_ / "sim.csv").string() + " --dtm " +
                      kDem + " --motion moving --cube " + (*dir_ / "cube.tif").string() + " -o " +
                      (*dir_ / "from_cube.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream c(*dir_ / "from_cube.csv"), d(*dir_ / "from_dsm.csv");
  std::stringstream sc, sd;
  sc << c.rdbuf();
  sd << d.rdbuf();
  EXPECT_EQ(sc.str(), sd.str());
}

TEST_F(CliTiles, DamagedFilesAndAbsurdPackingAreRefused) {
  const auto full = std::filesystem::file_size(*dir_ / "g.umt");
  std::filesystem::copy_file(*dir_ / "g.umt", *dir_ / "cut.umt",
                             std::filesystem::copy_options::overwrite_existing);
  std::filesystem::resize_file(*dir_ / "cut.umt", full / 2);
  auto r = test::run_umbra("-q tiles query " + (*dir_ / "cut.umt").string() +
                           " --centre 147900,6398600 --azimuths 10");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("cut.umt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
  std::ofstream(*dir_ / "not.umt") << "UMBRAOBS and more";
  r = test::run_umbra("-q tiles info " + (*dir_ / "not.umt").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("not an umbra tile file"), std::string::npos) << r.err;
  // 12 bits of 1 mm hold 4.1 m: the Gothenburg terrain spans more in a tile.
  r = test::run_umbra("-q tiles pack " + kDsm + " --dtm " + kDem + " --terrain-step 0.001 -o " +
                      (*dir_ / "fine.umt").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("more than 12 bits"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(*dir_ / "fine.umt"));
  r = test::run_umbra("-q tiles pack " + kDsm + " --dtm " + kDem + " --terrain-cell 7 -o " +
                      (*dir_ / "odd.umt").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("must divide"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace umbra

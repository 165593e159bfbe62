// bench/voxel_eval, the scorer of docs/voxel.md's tables, on a scene small enough to score by
// hand: a 20 x 20 m grid at 1 m with five footprints (three scored, one too low, one without
// rays) and open ground partly raised. Every figure it prints is checked against the sums
// worked out in the comments.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "tests/test_support.hpp"

namespace umbra {
namespace {

constexpr int kSide = 20;
constexpr double kX0 = 1000, kYTop = 2020;  // the grid's north-west corner, EPSG:3007
constexpr float kGround = 0.25f;            // the terrain everywhere

struct Block {
  int col0, row0, cols, rows;
};

// Cells of the three scored footprints, the low one (2 m) and the one without rays.
constexpr Block kA{2, 2, 5, 5}, kB{10, 2, 5, 5}, kC{2, 10, 5, 5}, kLow{10, 10, 3, 3},
    kNoRays{15, 15, 4, 4};

bool inside(const Block& b, int col, int row) {
  return col >= b.col0 && col < b.col0 + b.cols && row >= b.row0 && row < b.row0 + b.rows;
}

// The scene's grid: 1 m cells from the north-west corner (kX0, kYTop), EPSG:3007.
raster::Raster<float> grid(float fill) {
  raster::Raster<float> r = test::flat_dsm(kSide, kSide, fill);
  r.georef.transform.origin_x = kX0;
  r.georef.transform.origin_y = kYTop;
  return r;
}

std::string polygon(const Block& b) {
  const double x0 = kX0 + b.col0, x1 = x0 + b.cols, y1 = kYTop - b.row0, y0 = y1 - b.rows;
  std::ostringstream s;
  s << R"({"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[)"
    << "[" << x0 << "," << y0 << "],[" << x1 << "," << y0 << "],[" << x1 << "," << y1 << "],[" << x0
    << "," << y1 << "],[" << x0 << "," << y0 << "]]]}}";
  return s.str();
}

// voxel_eval prints its JSON on stdout and its errors on stderr.
test::RunResult run(const std::string& arguments) {
  return test::run_binary(VOXEL_EVAL_BINARY, arguments);
}

TEST(VoxelEval, ScoresAHandWorkedScene) {
  test::TempDir dir;
  raster::Raster<float> dsm = grid(kGround), height = grid(kGround), rays = grid(5);
  int open_cells = 0;
  for (int row = 0; row < kSide; ++row)
    for (int col = 0; col < kSide; ++col) {
      const auto i = static_cast<std::size_t>(row * kSide + col);
      float& s = dsm.data[i];
      float& h = height.data[i];
      if (inside(kA, col, row)) {
        s = 10.25f, h = 11.25f;  // 10 m tall, estimated 1 m high
      } else if (inside(kB, col, row)) {
        // 4 m with 3 of its 25 cells at 5 m: the 90th percentile is 4.25 + 0.6 = 4.85 m.
        s = (row - kB.row0) * kB.cols + (col - kB.col0) < 3 ? 5.25f : 4.25f;
        h = 2.25f;  // 2.6 m low
      } else if (inside(kC, col, row)) {
        // 6 m; 13 of its 25 columns at +0.5 m, 12 at 20 m: the median column is +0.5 m.
        s = 6.25f;
        h = (row - kC.row0) * kC.cols + (col - kC.col0) < 13 ? 6.75f : 20.25f;
      } else if (inside(kLow, col, row)) {
        s = 2.25f, h = 2.25f;  // 2 m: under --min-height 2.5
      } else if (inside(kNoRays, col, row)) {
        s = 8.25f, h = NAN, rays.data[i] = 0;  // no ray crossed it
      } else if (open_cells++ < 30) {
        h = 3.25f;  // 30 of the 300 open cells stand 3 m above the terrain, the rest on it
      }
    }
  ASSERT_EQ(open_cells, 300);
  const raster::Raster<float> dtm = grid(kGround), zero = grid(0);
  test::write_test_geotiff(dir / "dsm.tif", std::vector{dsm});
  test::write_test_geotiff(dir / "dtm.tif", std::vector{dtm});
  // The height raster's bands: height_m, height_low_m, height_high_m, rays, los, blocked.
  test::write_test_geotiff(dir / "h.tif", {height, zero, zero, rays, zero, zero});
  {
    std::ofstream f(dir / "fp.geojson");
    f << R"({"type":"FeatureCollection","crs":{"type":"name","properties":{"name":)"
      << R"("urn:ogc:def:crs:EPSG::3007"}},"features":[)" << polygon(kA) << "," << polygon(kB)
      << "," << polygon(kC) << "," << polygon(kLow) << "," << polygon(kNoRays) << "]}\n";
  }
  const test::RunResult r =
      run("--heights " + (dir / "h.tif").string() + " --dsm " + (dir / "dsm.tif").string() +
          " --dtm " + (dir / "dtm.tif").string() + " --footprints " +
          (dir / "fp.geojson").string() + " --per-footprint " + (dir / "pf.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["footprints_scored"], 3);
  EXPECT_EQ(doc["footprints_without_evidence"], 1);
  EXPECT_EQ(doc["footprints_below_min_height"], 1);
  // Errors +1, -2.6, +0.5: |e| sorted 0.5, 1, 2.6 -> median 1, p90 1 + 0.8 * 1.6 = 2.28;
  // signed 0.5.
  EXPECT_NEAR(doc["roof_error_median_abs_m"].get<double>(), 1.0, 1e-9);
  EXPECT_NEAR(doc["roof_error_p90_abs_m"].get<double>(), 2.28, 1e-6);
  EXPECT_NEAR(doc["roof_error_median_m"].get<double>(), 0.5, 1e-9);
  // Over the columns with rays (LOD1 metres above the terrain): estimated 25*11 + 25*2 +
  // 13*6.5 + 12*20 + 9*2 + 30*3 = 757.5, true 25*10 + (22*4 + 3*5) + 25*6 + 9*2 = 521, both 25*10 +
  // 25*2 + 25*6 + 9*2 = 468.
  EXPECT_NEAR(doc["voxel_precision"].get<double>(), 468.0 / 757.5, 1e-9);
  EXPECT_NEAR(doc["voxel_recall"].get<double>(), 468.0 / 521.0, 1e-9);
  EXPECT_EQ(doc["open_columns"], 300);
  EXPECT_NEAR(doc["open_columns_raised_share"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(doc["open_column_median_excess_m"].get<double>(), 0.0, 1e-9);
  // The scored three have 25 columns each: all small by default, none off by more than 3 m.
  EXPECT_EQ(doc["small_footprints_scored"], 3);
  EXPECT_EQ(doc["small_footprints_far_off"], 0);
  // One row per scored footprint, in input order (index 0 is A: 25 columns of 5 rays).
  const std::string csv = test::file_bytes(dir / "pf.csv");
  EXPECT_NE(csv.find("\n0,10.25,0.25,11.25,1.00,25,125\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n1,4.85,0.25,2.25,-2.60,25,125\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2,6.25,0.25,6.75,0.50,25,125\n"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("\n3,"), std::string::npos) << csv;
  // Off by more than 2 m: only B (-2.6 m); with 24 columns at most, none of them is small.
  const std::string args = "--heights " + (dir / "h.tif").string() + " --dsm " +
                           (dir / "dsm.tif").string() + " --dtm " + (dir / "dtm.tif").string() +
                           " --footprints " + (dir / "fp.geojson").string();
  for (const auto& [columns, small, far] : {std::tuple{25, 3, 1}, std::tuple{24, 0, 0}}) {
    const test::RunResult t = run(args + " --far-m 2 --small-columns " + std::to_string(columns));
    ASSERT_EQ(t.exit_code, 0) << t.err;
    const auto d = nlohmann::json::parse(t.out);
    EXPECT_EQ(d["small_footprints_scored"], small) << columns;
    EXPECT_EQ(d["small_footprints_far_off"], far) << columns;
  }
}

TEST(VoxelEval, RefusesAMissingRasterInOneLine) {
  test::TempDir dir;
  const test::RunResult r =
      run("--heights " + (dir / "none.tif").string() + " --dsm x --dtm y --footprints z");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("voxel_eval: "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("none.tif"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace umbra

// bench/voxel_eval, the scorer of docs/voxel.md's tables, on a scene small enough to score by
// hand: a 20 x 20 m grid at 1 m with five footprints (three scored, one too low, one without
// rays) and open ground partly raised. Every figure it prints is checked against the sums
// worked out in the comments.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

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

raster::Raster<float> grid(float fill) {
  raster::Raster<float> r = test::flat_dsm(kSide, kSide, fill);
  r.georef.crs_wkt = test::metric_crs_wkt();
  return r;
}

void write_gtiff(const std::filesystem::path& path,
                 const std::vector<raster::Raster<float>>& bands) {
  raster::ensure_gdal_registered();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = driver->Create(path.c_str(), kSide, kSide, static_cast<int>(bands.size()),
                                   GDT_Float32, nullptr);
  double gt[6] = {kX0, 1, 0, kYTop, 0, -1};
  ds->SetGeoTransform(gt);
  ds->SetProjection(test::metric_crs_wkt().c_str());
  for (std::size_t b = 0; b < bands.size(); ++b) {
    std::vector<float> pixels = bands[b].data;
    ASSERT_EQ(ds->GetRasterBand(static_cast<int>(b + 1))
                  ->RasterIO(GF_Write, 0, 0, kSide, kSide, pixels.data(), kSide, kSide, GDT_Float32,
                             0, 0, nullptr),
              CE_None);
  }
  GDALClose(ds);
}

std::string polygon(const Block& b) {
  const double x0 = kX0 + b.col0, x1 = x0 + b.cols, y1 = kYTop - b.row0, y0 = y1 - b.rows;
  std::ostringstream s;
  s << R"({"type":"Feature","properties":{},"geometry":{"type":"Polygon","coordinates":[[)"
    << "[" << x0 << "," << y0 << "],[" << x1 << "," << y0 << "],[" << x1 << "," << y1 << "],[" << x0
    << "," << y1 << "],[" << x0 << "," << y0 << "]]]}}";
  return s.str();
}

int run(const std::string& arguments, std::string& out) {
  test::TempDir dir;
  const auto path = dir / "stdout";
  const std::string command =
      std::string(VOXEL_EVAL_BINARY) + " " + arguments + " >" + path.string() + " 2>&1 </dev/null";
  const int status = std::system(command.c_str());
  out = test::file_bytes(path);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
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
  write_gtiff(dir / "dsm.tif", {dsm});
  write_gtiff(dir / "dtm.tif", {dtm});
  // The height raster's bands: height_m, height_low_m, height_high_m, rays, los, blocked.
  write_gtiff(dir / "h.tif", {height, zero, zero, rays, zero, zero});
  {
    std::ofstream f(dir / "fp.geojson");
    f << R"({"type":"FeatureCollection","crs":{"type":"name","properties":{"name":)"
      << R"("urn:ogc:def:crs:EPSG::3007"}},"features":[)" << polygon(kA) << "," << polygon(kB)
      << "," << polygon(kC) << "," << polygon(kLow) << "," << polygon(kNoRays) << "]}\n";
  }
  std::string out;
  ASSERT_EQ(run("--heights " + (dir / "h.tif").string() + " --dsm " + (dir / "dsm.tif").string() +
                    " --dtm " + (dir / "dtm.tif").string() + " --footprints " +
                    (dir / "fp.geojson").string() + " --per-footprint " + (dir / "pf.csv").string(),
                out),
            0)
      << out;
  const auto doc = nlohmann::json::parse(out);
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
  // One row per scored footprint, in input order (index 0 is A: 25 columns of 5 rays).
  const std::string csv = test::file_bytes(dir / "pf.csv");
  EXPECT_NE(csv.find("\n0,10.25,0.25,11.25,1.00,25,125\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n1,4.85,0.25,2.25,-2.60,25,125\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2,6.25,0.25,6.75,0.50,25,125\n"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("\n3,"), std::string::npos) << csv;
}

TEST(VoxelEval, RefusesAMissingRasterInOneLine) {
  test::TempDir dir;
  std::string out;
  EXPECT_NE(
      run("--heights " + (dir / "none.tif").string() + " --dsm x --dtm y --footprints z", out), 0);
  EXPECT_NE(out.find("voxel_eval: "), std::string::npos) << out;
  EXPECT_NE(out.find("none.tif"), std::string::npos) << out;
}

}  // namespace
}  // namespace umbra

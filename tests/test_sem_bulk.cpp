// Bulk SEM: tiling, target masks, derived rasters, the cube format and its golden checksums.
#include <fmt/format.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/angles.hpp"
#include "raster/sem_bulk.hpp"
#include "raster/sem_cube.hpp"
#include "raster/sem_products.hpp"
#include "tests/sem_test_util.hpp"
#include "tests/test_backends.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using raster::RasterSource;

std::vector<std::uint8_t> read_band_bytes(const std::filesystem::path& path, int band) {
  raster::ensure_gdal_registered();
  auto* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  const int w = ds->GetRasterXSize(), h = ds->GetRasterYSize();
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * h);
  EXPECT_EQ(CE_None, ds->GetRasterBand(band)->RasterIO(GF_Read, 0, 0, w, h, out.data(), w, h,
                                                       GDT_Byte, 0, 0, nullptr));
  GDALClose(ds);
  return out;
}

RasterSource gothenburg() {
  return RasterSource::open(test::data_dir() / "gothenburg/DSM_KRbig.tif",
                            raster::GridCheck::metric_north_up);
}

TEST(SemProducts, QuantisationRoundsUpAndClampsNegatives) {
  EXPECT_EQ(raster::quantise_mask(-3.0f), 0);
  EXPECT_EQ(raster::quantise_mask(0.0f), 0);
  EXPECT_EQ(raster::quantise_mask(0.01f), 1);
  EXPECT_EQ(raster::quantise_mask(0.5f), 1);
  EXPECT_EQ(raster::quantise_mask(0.51f), 2);
  EXPECT_EQ(raster::quantise_mask(89.9f), 180);
  EXPECT_EQ(raster::quantise_mask(std::nanf("")), raster::kCubeNodata);
}

TEST(SemProducts, SkyViewFactorOfKnownMasks) {
  const std::vector<float> open(360, 0.0f), walls(360, 30.0f), below(360, -10.0f);
  EXPECT_DOUBLE_EQ(raster::sky_view_factor(open), 1.0);
  EXPECT_DOUBLE_EQ(raster::sky_view_factor(below), 1.0);
  EXPECT_NEAR(raster::sky_view_factor(walls), 0.75, 1e-12);      // 1 - sin^2(30)
  EXPECT_NEAR(raster::visible_sky_fraction(walls), 0.5, 1e-12);  // 1 - sin(30)
  EXPECT_NEAR(raster::mean_mask(walls), 30.0, 1e-12);
  std::vector<float> half(360, 0.0f);
  for (int a = 0; a < 180; ++a) half[a] = 45.0f;
  EXPECT_NEAR(raster::open_sky_share(half, 15.0), 0.5, 1e-12);
  EXPECT_NEAR(raster::sky_view_factor(half), 0.75, 1e-12);
}

TEST(SemBulk, TiledBulkEqualsTheWholeDsmInMemory) {
  test::TempDir dir;
  const auto dsm = gothenburg();
  kernels::SemSettings s;
  s.azimuth_step_deg = 10.0;
  s.max_distance_m = 40.0;
  raster::BulkOutputs out;
  out.cube = dir / "cube.tif";
  out.float_cube = true;
  out.tile_size = 64;  // several tiles with halos of 41 cells
  auto backend = kernels::make_cpu_backend();
  const auto summary = raster::run_bulk_sem(dsm, raster::TargetMask::all(), s, out, *backend);
  EXPECT_EQ(summary.targets, 234u * 223u);
  EXPECT_EQ(summary.tiles, 4u * 4u);
  // The whole DSM at once, in memory.
  const auto whole = dsm.read_all();
  const auto targets = test::all_cells(whole.width(), whole.height());
  const auto reference = test::run_sem(whole, targets, s, *backend);
  const auto cube = RasterSource::open(*out.cube, raster::GridCheck::any);
  const auto info = raster::read_cube_info(cube);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->settings.azimuth_count(), 36);
  EXPECT_TRUE(info->is_float);
  for (int a = 0; a < 36; a += 5) {
    const auto band = raster::cube_band_deg(cube, *info, a * 10.0);
    for (std::size_t i = 0; i < targets.size(); ++i)
      ASSERT_EQ(band.data[i], reference.elevation_deg[i * 36 + a]) << "cell " << i << " band " << a;
  }
}

TEST(SemBulk, PolygonMaskSelectsCellsInsideAndLeavesTheRestNodata) {
  test::TempDir dir;
  const auto dsm = gothenburg();
  // A square polygon: cells whose centre lies inside are targets.
  const auto& t = dsm.georef().transform;
  const double x0 = t.origin_x + 100, y0 = t.origin_y - 150, x1 = x0 + 20, y1 = y0 + 10;
  const auto geojson = dir / "square.geojson";
  std::ofstream(geojson) << fmt::format(
      R"({{"type":"FeatureCollection","crs":{{"type":"name","properties":{{"name":"urn:ogc:def:crs:EPSG::3007"}}}},
      "features":[{{"type":"Feature","properties":{{}},"geometry":{{"type":"Polygon","coordinates":[[[{0},{1}],[{2},{1}],[{2},{3}],[{0},{3}],[{0},{1}]]]}}}}]}})",
      x0, y0, x1, y1);
  kernels::SemSettings s;
  s.azimuth_step_deg = 90.0;
  raster::BulkOutputs out;
  out.cube = dir / "cube.tif";
  out.svf = dir / "svf.tif";
  auto backend = kernels::make_cpu_backend();
  const auto mask = raster::TargetMask::open(geojson, dsm.georef());
  const auto summary = raster::run_bulk_sem(dsm, mask, s, out, *backend);
  EXPECT_EQ(summary.targets, 20u * 10u);
  const auto bytes = read_band_bytes(*out.cube, 1);
  std::size_t targets = 0;
  for (std::int64_t r = 0; r < dsm.georef().height; ++r)
    for (std::int64_t c = 0; c < dsm.georef().width; ++c) {
      const bool inside = c >= 100 && c < 120 && r >= 140 && r < 150;
      const std::uint8_t v = bytes[r * dsm.georef().width + c];
      if (inside) ++targets;
      EXPECT_EQ(v == raster::kCubeNodata, !inside) << r << "," << c;
    }
  EXPECT_EQ(targets, 200u);
  const auto svf = RasterSource::open(*out.svf, raster::GridCheck::any).read_all();
  EXPECT_TRUE(std::isnan(svf.at(0, 0)));
  EXPECT_GT(svf.at(145, 110), 0.0f);
  EXPECT_LE(svf.at(145, 110), 1.0f);
}

TEST(SemBulk, TargetLayerInAnotherCrsIsReprojected) {
  test::TempDir dir;
  const auto dsm = gothenburg();
  kernels::SemSettings s;
  s.azimuth_step_deg = 90.0;
  auto backend = kernels::make_cpu_backend();
  raster::BulkOutputs out;
  out.svf = dir / "native.tif";
  const auto native = raster::run_bulk_sem(
      dsm,
      raster::TargetMask::open(test::data_dir() / "gothenburg/mask_layer.geojson", dsm.georef()), s,
      out, *backend);
  out.svf = dir / "wgs84.tif";
  const auto wgs84 = raster::run_bulk_sem(
      dsm,
      raster::TargetMask::open(
          test::source_dir() / "tests/data/gothenburg_mask_layer_wgs84.geojson", dsm.georef()),
      s, out, *backend);
  EXPECT_EQ(native.targets, 190u * 130u);  // the rectangle is 190 m x 130 m of 1 m cells
  // Reprojection bends the edges a little: the same cells up to a one-cell border.
  EXPECT_NEAR(static_cast<double>(wgs84.targets), static_cast<double>(native.targets),
              2.0 * (190 + 130));
}

TEST(SemBulk, CubeToPointsMatchesPointModeWithinOneQuantum) {
  test::TempDir dir;
  const auto dsm = gothenburg();
  kernels::SemSettings s;
  s.azimuth_step_deg = 5.0;
  raster::BulkOutputs out;
  out.cube = dir / "cube.tif";
  auto backend = kernels::make_cpu_backend();
  raster::run_bulk_sem(dsm, raster::TargetMask::all(), s, out, *backend);
  const std::vector<raster::WorldPoint> points = {{"a", 147830.0, 6398690.0},
                                                  {"b", 147760.2, 6398600.7}};
  const auto direct = raster::sem_at_points(dsm, points, s, *backend);
  const auto cube = RasterSource::open(*out.cube, raster::GridCheck::any);
  const auto from_cube = raster::cube_masks_at(cube, *raster::read_cube_info(cube), points);
  for (std::size_t p = 0; p < points.size(); ++p)
    for (int a = 0; a < 72; ++a) {
      const double exact = std::max(0.0f, direct[p].elevation_deg[a]);
      const double stored = from_cube[p].elevation_deg[a];
      EXPECT_GE(stored, exact - 1e-6);  // rounded up: never under-predicts blockage
      EXPECT_LT(stored, exact + raster::kCubeStepDeg);
      EXPECT_EQ(from_cube[p].edge_reached[a], direct[p].edge_reached[a]);
    }
}

// Golden checksums of the demo cube (GDAL band checksums). Regenerate with
// tests/regenerate_goldens.sh after an intended change of the algorithm, and say why.
class SemBulkOnBackend : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override { UMBRA_OPEN_BACKEND_OR_SKIP(backend, GetParam()); }
  std::unique_ptr<kernels::Backend> backend;
};

// Every backend must reproduce the CPU-made goldens byte for byte.
TEST_P(SemBulkOnBackend, GothenburgCubeMatchesGoldenChecksums) {
  std::ifstream in(test::source_dir() / "tests/data/golden_sem_gothenburg.json");
  ASSERT_TRUE(in.good());
  const auto golden = nlohmann::json::parse(in);
  test::TempDir dir;
  const auto dsm = gothenburg();
  kernels::SemSettings s;
  s.azimuth_step_deg = golden["azimuth_step_deg"].get<double>();
  raster::BulkOutputs out;
  out.cube = dir / "cube.tif";
  raster::run_bulk_sem(dsm, raster::TargetMask::all(), s, out, *backend);
  auto* ds = static_cast<GDALDataset*>(GDALOpen(out.cube->c_str(), GA_ReadOnly));
  for (const auto& [band, checksum] : golden["band_checksums"].items()) {
    GDALRasterBand* b = ds->GetRasterBand(std::stoi(band));
    EXPECT_EQ(GDALChecksumImage(b, 0, 0, b->GetXSize(), b->GetYSize()), checksum.get<int>())
        << "band " << band;
  }
  GDALClose(ds);
}

INSTANTIATE_TEST_SUITE_P(Backends, SemBulkOnBackend, ::testing::ValuesIn(test::kernel_backends()),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace umbra

// Bulk SEM beyond one process: a tile plan of the Bilbao DSM computed by 4 processes (GNU
// parallel, or xargs -P where it is not installed) and mosaicked gives the one-process cube's
// values, and the same COG byte for byte; tiles are idempotent; a changed DSM, a missing tile
// and a tile outside the plan are refused with one line. The derived rasters tile the same way,
// --visible-count included.
#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>

#include "test_support.hpp"

namespace umbra {
namespace {

const std::string kSettings = " --all --azimuth-step 30 --max-distance 200 ";

std::vector<std::uint8_t> all_bands(const std::filesystem::path& path) {
  GDALAllRegister();
  std::unique_ptr<GDALDataset> ds(
      GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  EXPECT_TRUE(ds) << path;
  if (!ds) return {};
  const int w = ds->GetRasterXSize(), h = ds->GetRasterYSize(), n = ds->GetRasterCount();
  const GDALDataType type = ds->GetRasterBand(1)->GetRasterDataType();
  const int size = GDALGetDataTypeSizeBytes(type);
  std::vector<std::uint8_t> v(static_cast<std::size_t>(w) * h * n * size);
  EXPECT_EQ(ds->RasterIO(GF_Read, 0, 0, w, h, v.data(), w, h, type, n, nullptr, 0, 0, 0, nullptr),
            CE_None);
  return v;
}

std::string bytes_of(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(TilePlan, FourProcessesGiveTheOneProcessCube) {
  test::TempDir dir;
  const std::string dsm = (test::data_dir() / "bilbao/BDSM.tif").string();
  const std::string plan = (dir / "plan.json").string();
  // --visible-count over three epochs: the plan stores the satellites' directions.
  const std::string sky = " --nav " +
                          (test::data_dir() / "gnss/smartloc_berlin/brdc1580.16n").string() +
                          " --time 2016-06-06T11:10:00 --until 2016-06-06T12:10:00 --every 1800 ";
  auto r = test::run_umbra("-q sem " + dsm + kSettings + "-o " + (dir / "one.tif").string() +
                           " --svf " + (dir / "one_svf.tif").string() + " --visible-count " +
                           (dir / "one_vis.tif").string() + sky);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("sem " + dsm + kSettings + "--svf svf --visible-count vis" + sky + "--plan " +
                      plan + " --tiles 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("4 tiles of 768 cells"), std::string::npos) << r.err;

  const std::string umbra = test::umbra_binary().string();
  const bool have_parallel = std::system("command -v parallel >/dev/null 2>&1") == 0;
  const std::string engine =
      have_parallel ? "parallel -j 4 " + umbra + " -q sem --plan " + plan + " --tile {} ::: 0 1 2 3"
                    : "printf '0\\n1\\n2\\n3\\n' | xargs -P 4 -I{} " + umbra + " -q sem --plan " +
                          plan + " --tile {}";
  if (!have_parallel) std::fprintf(stderr, "GNU parallel not installed: xargs -P 4 instead\n");
  ASSERT_EQ(std::system(engine.c_str()), 0) << engine;

  r = test::run_umbra("-q mosaic " + plan + " -o " + (dir / "m.vrt").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q mosaic " + plan + " -o " + (dir / "m.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto one = all_bands(dir / "one.tif");
  ASSERT_EQ(one.size(), 1359u * 1359u * 12u);
  EXPECT_TRUE(one == all_bands(dir / "m.vrt"));
  EXPECT_TRUE(one == all_bands(dir / "m.tif"));
  EXPECT_TRUE(all_bands(dir / "one_svf.tif") == all_bands(dir / "m.svf.vrt"));
  const auto visible = all_bands(dir / "one_vis.tif");
  ASSERT_EQ(visible.size(), 1359u * 1359u * 3u * 4u);
  EXPECT_TRUE(visible == all_bands(dir / "m.visible.vrt"));
  // The mosaic's COG is the one-process cube's COG, byte for byte.
  r = test::run_umbra("-q convert " + (dir / "one.tif").string() + " " +
                      (dir / "one_cog.tif").string() + " --cog");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(bytes_of(dir / "one_cog.tif") == bytes_of(dir / "m.tif"));

  // A complete tile is not recomputed; an incomplete one stops the mosaic with its name.
  r = test::run_umbra("sem --plan " + plan + " --tile 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("tile 2 of 4: already complete"), std::string::npos) << r.err;
  std::filesystem::remove(dir / "plan.tiles/tile_3.done");
  r = test::run_umbra("-q mosaic " + plan + " -o " + (dir / "again.vrt").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("tile 3 of 4 is missing or incomplete"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "again.vrt"));
  r = test::run_umbra("-q sem --plan " + plan + " --tile 4");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--tile 4: the plan"), std::string::npos) << r.err;
}

// The plan keeps a checksum of the DSM's values per tile; a tile run checks the tiles its window
// reads (the tile and its halo), so a change far away does not stop it.
TEST(TilePlan, AChangedDsmIsRefused) {
  test::TempDir dir;
  const auto dsm = dir / "dsm.tif";
  std::filesystem::copy_file(test::data_dir() / "bilbao/BDSM.tif", dsm);
  const std::string plan = (dir / "plan.json").string();
  auto r =
      test::run_umbra("-q sem " + dsm.string() + kSettings + "--plan " + plan + " --tile-size 256");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {  // one cell of the last tile (rows and columns 1280..1358) raised by 1 m
    GDALAllRegister();
    std::unique_ptr<GDALDataset> ds(
        GDALDataset::Open(dsm.c_str(), GDAL_OF_RASTER | GDAL_OF_UPDATE));
    ASSERT_TRUE(ds);
    float v = 0;
    GDALRasterBand* b = ds->GetRasterBand(1);
    ASSERT_EQ(b->RasterIO(GF_Read, 1300, 1300, 1, 1, &v, 1, 1, GDT_Float32, 0, 0), CE_None);
    v += 1.0f;
    ASSERT_EQ(b->RasterIO(GF_Write, 1300, 1300, 1, 1, &v, 1, 1, GDT_Float32, 0, 0), CE_None);
  }
  // Tile 0 (rows and columns 0..255, halo 82 cells) reads tiles 0, 1, 6 and 7 only.
  r = test::run_umbra("-q sem --plan " + plan + " --tile 0");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = test::run_umbra("-q sem --plan " + plan + " --tile 28");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("the DSM's values in tile 35 (rows 1280..1358, columns 1280..1358) changed "
                       "since the plan"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "plan.tiles/tile_28.tif"));
  // Tile 0 finished after the change and is kept by a rerun, but the mosaic checks the whole
  // DSM: no mosaic joins tiles of two DSMs.
  r = test::run_umbra("-q mosaic " + plan + " -o " + (dir / "m.vrt").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("the DSM's values in tile 35"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.vrt"));
  r = test::run_umbra("-q sem " + dsm.string() + kSettings + "--plan " + plan);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--tiles N or --tile-size"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace umbra

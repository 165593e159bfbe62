#include "raster/sem_plan.hpp"

#include <fmt/format.h>
#include <gdal_priv.h>
#include <gdal_utils.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "core/error.hpp"
#include "core/output_file.hpp"

namespace umbra::raster {
namespace {

std::uint64_t fnv1a(const char* data, std::size_t n, std::uint64_t h) {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ull;
  }
  return h;
}
constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ull;

nlohmann::json plan_json(const SemPlan& p) {
  nlohmann::json tiles = nlohmann::json::array();
  for (std::size_t k = 0; k < p.tiles.size(); ++k) {
    const GridRegion& t = p.tiles[k];
    tiles.push_back(
        {{"index", k}, {"row", t.row}, {"col", t.col}, {"width", t.width}, {"height", t.height}});
  }
  return {{"format", kSemPlanFormat},
          {"version", kSemPlanVersion},
          {"dsm", p.dsm.string()},
          {"dsm_checksum", p.dsm_checksum},
          {"dsm_tile_checksums", p.dsm_tile_checksums},
          {"dsm_width", p.dsm_width},
          {"dsm_height", p.dsm_height},
          {"plan_tile_cells", p.plan_tile},
          {"halo_cells", p.halo_cells},
          {"whole_dsm_halo", p.whole_dsm_halo},
          {"memory_estimate_bytes", p.memory_estimate_bytes},
          {"bulk", p.bulk},
          {"products", p.products},
          {"tiles", tiles}};
}

}  // namespace

namespace {

std::string hex(std::uint64_t h) { return fmt::format("{:016x}", h); }

std::string region_checksum(const RasterSource& dsm, const GridRegion& r,
                            std::int64_t& valid_cells) {
  constexpr std::int64_t kStripRows = 256;
  std::uint64_t h = kFnvOffset;
  for (std::int64_t row = r.row; row < r.row + r.height; row += kStripRows) {
    const std::int64_t rows = std::min(kStripRows, r.row + r.height - row);
    const Raster<float> strip = dsm.read_window(row, r.col, r.width, rows);
    h = fnv1a(reinterpret_cast<const char*>(strip.data.data()), strip.data.size() * sizeof(float),
              h);
    valid_cells +=
        std::count_if(strip.data.begin(), strip.data.end(), [](float v) { return !std::isnan(v); });
  }
  return hex(h);
}

std::string checksum_of_checksums(const std::vector<std::string>& tiles) {
  std::uint64_t h = kFnvOffset;
  for (const auto& t : tiles) h = fnv1a(t.data(), t.size(), h);
  return hex(h);
}

}  // namespace

DsmChecksums dsm_checksums(const RasterSource& dsm, const std::vector<GridRegion>& tiles) {
  DsmChecksums c;
  for (const GridRegion& t : tiles) c.tiles.push_back(region_checksum(dsm, t, c.valid_cells));
  c.whole = checksum_of_checksums(c.tiles);
  return c;
}

std::vector<std::size_t> tiles_read_by(const SemPlan& plan, std::size_t k) {
  const GridRegion& t = plan.tiles.at(k);
  const std::int64_t h = plan.halo_cells;
  const std::int64_t row0 = t.row - h, row1 = t.row + t.height + h;
  const std::int64_t col0 = t.col - h, col1 = t.col + t.width + h;
  std::vector<std::size_t> read;
  for (std::size_t j = 0; j < plan.tiles.size(); ++j) {
    const GridRegion& o = plan.tiles[j];
    if (o.row < row1 && o.row + o.height > row0 && o.col < col1 && o.col + o.width > col0)
      read.push_back(j);
  }
  return read;
}

void verify_dsm_tiles(const SemPlan& plan, const std::filesystem::path& plan_path,
                      const RasterSource& dsm, const std::vector<std::size_t>& tiles) {
  if (dsm.georef().width != plan.dsm_width || dsm.georef().height != plan.dsm_height)
    fail("{}: {}x{} cells, not the {}x{} grid of the plan {}; make a new plan", plan.dsm.string(),
         dsm.georef().width, dsm.georef().height, plan.dsm_width, plan.dsm_height,
         plan_path.string());
  for (const std::size_t j : tiles) {
    std::int64_t valid = 0;
    const std::string now = region_checksum(dsm, plan.tiles[j], valid);
    if (now != plan.dsm_tile_checksums[j])
      fail(
          "{}: the DSM's values in tile {} (rows {}..{}, columns {}..{}) changed since the plan {} "
          "was made (checksum {} now, {} then); make a new plan",
          plan.dsm.string(), j, plan.tiles[j].row, plan.tiles[j].row + plan.tiles[j].height - 1,
          plan.tiles[j].col, plan.tiles[j].col + plan.tiles[j].width - 1, plan_path.string(), now,
          plan.dsm_tile_checksums[j]);
  }
}

void verify_dsm_for_tile(const SemPlan& plan, const std::filesystem::path& plan_path,
                         const RasterSource& dsm, std::size_t k) {
  verify_dsm_tiles(plan, plan_path, dsm, tiles_read_by(plan, k));
}

std::vector<GridRegion> plan_tiles(std::int64_t width, std::int64_t height, std::int64_t plan_tile,
                                   std::int64_t bulk_tile) {
  const std::int64_t t = (plan_tile + bulk_tile - 1) / bulk_tile * bulk_tile;
  std::vector<GridRegion> tiles;
  for (std::int64_t row = 0; row < height; row += t)
    for (std::int64_t col = 0; col < width; col += t)
      tiles.push_back({row, col, std::min(t, width - col), std::min(t, height - row)});
  return tiles;
}

std::int64_t plan_tile_for_count(std::int64_t width, std::int64_t height, std::int64_t count,
                                 std::int64_t bulk_tile) {
  for (std::int64_t t = bulk_tile;; t += bulk_tile) {
    const std::int64_t n = ((width + t - 1) / t) * ((height + t - 1) / t);
    if (n <= count) return t;
  }
}

void write_sem_plan(const std::filesystem::path& path, const SemPlan& plan) {
  write_text_file(path, [&](std::ostream& out) { out << plan_json(plan).dump(2) << '\n'; });
}

SemPlan read_sem_plan(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open the plan", path.string());
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not a plan (JSON: {})", path.string(), e.what());
  }
  if (!j.is_object() || j.value("format", "") != kSemPlanFormat)
    fail("{}: not an umbra SEM plan (no \"format\": \"{}\")", path.string(), kSemPlanFormat);
  if (j.value("version", 0) != kSemPlanVersion)
    fail("{}: plan version {} (this umbra reads version {})", path.string(), j.value("version", 0),
         kSemPlanVersion);
  try {
    SemPlan p;
    p.dsm = j.at("dsm").get<std::string>();
    p.dsm_checksum = j.at("dsm_checksum").get<std::string>();
    p.dsm_tile_checksums = j.at("dsm_tile_checksums").get<std::vector<std::string>>();
    p.dsm_width = j.at("dsm_width").get<std::int64_t>();
    p.dsm_height = j.at("dsm_height").get<std::int64_t>();
    p.plan_tile = j.at("plan_tile_cells").get<std::int64_t>();
    p.halo_cells = j.at("halo_cells").get<std::int64_t>();
    p.whole_dsm_halo = j.at("whole_dsm_halo").get<bool>();
    p.memory_estimate_bytes = j.at("memory_estimate_bytes").get<double>();
    p.bulk = j.at("bulk");
    p.products = j.at("products").get<std::vector<std::string>>();
    for (const auto& t : j.at("tiles"))
      p.tiles.push_back({t.at("row").get<std::int64_t>(), t.at("col").get<std::int64_t>(),
                         t.at("width").get<std::int64_t>(), t.at("height").get<std::int64_t>()});
    if (p.tiles.empty()) fail("no tiles");
    if (p.dsm_tile_checksums.size() != p.tiles.size())
      fail("{} tiles but {} tile checksums", p.tiles.size(), p.dsm_tile_checksums.size());
    return p;
  } catch (const nlohmann::json::exception& e) {
    fail("{}: damaged plan ({})", path.string(), e.what());
  } catch (const Error& e) {
    fail("{}: damaged plan ({})", path.string(), e.what());
  }
}

std::string plan_checksum(const SemPlan& plan) {
  const std::string text = plan_json(plan).dump();
  return hex(fnv1a(text.data(), text.size(), kFnvOffset));
}

std::filesystem::path tile_product_path(const std::filesystem::path& dir, std::size_t tile,
                                        const std::string& product) {
  return dir / (product == "cube" ? fmt::format("tile_{}.tif", tile)
                                  : fmt::format("tile_{}.{}.tif", tile, product));
}

std::filesystem::path tile_marker_path(const std::filesystem::path& dir, std::size_t tile) {
  return dir / fmt::format("tile_{}.done", tile);
}

bool tile_complete(const SemPlan& plan, const std::filesystem::path& dir, std::size_t tile) {
  std::ifstream in(tile_marker_path(dir, tile));
  std::string checksum;
  if (!(in >> checksum) || checksum != plan_checksum(plan)) return false;
  for (const auto& product : plan.products)
    if (!std::filesystem::is_regular_file(tile_product_path(dir, tile, product))) return false;
  return true;
}

void mark_tile_complete(const SemPlan& plan, const std::filesystem::path& dir, std::size_t tile) {
  write_text_file(tile_marker_path(dir, tile),
                  [&](std::ostream& out) { out << plan_checksum(plan) << '\n'; });
}

std::filesystem::path default_tiles_dir(const std::filesystem::path& plan_path) {
  return plan_path.parent_path() / (plan_path.stem().string() + ".tiles");
}

namespace {

// The tiles copied into one tiled, pixel-interleaved GeoTIFF at `path`, strip by strip of 128
// rows reading all bands at once (GDAL's VRT reads a 360-band cube band by band and decompresses
// every block 360 times: minutes instead of seconds), with the first tile's georeference,
// metadata, band names and nodata.
void copy_tiles_into_geotiff(const SemPlan& plan, const std::vector<std::string>& files,
                             const std::filesystem::path& path, Compression compression) {
  GDALDataset* first = GDALDataset::Open(files.front().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
  if (first == nullptr) fail("{}: cannot open", files.front());
  const int bands = first->GetRasterCount();
  const GDALDataType type = first->GetRasterBand(1)->GetRasterDataType();
  GDALDriver* gtiff = GetGDALDriverManager()->GetDriverByName("GTiff");
  const std::string compress =
      std::string("COMPRESS=") + (compression == Compression::zstd ? "ZSTD" : "DEFLATE");
  const char* options[] = {
      "TILED=YES",      "BLOCKXSIZE=128",   "BLOCKYSIZE=128", "INTERLEAVE=PIXEL",
      compress.c_str(), "BIGTIFF=IF_SAFER", nullptr};
  GDALDataset* out =
      gtiff->Create(path.c_str(), static_cast<int>(plan.dsm_width),
                    static_cast<int>(plan.dsm_height), bands, type, const_cast<char**>(options));
  if (out == nullptr) {
    GDALClose(first);
    fail("{}: cannot create ({})", path.string(), CPLGetLastErrorMsg());
  }
  // The whole grid's georeference: the first tile's origin is the DSM's (tile 0 is at 0, 0).
  double t[6];
  first->GetGeoTransform(t);
  out->SetGeoTransform(t);
  out->SetProjection(first->GetProjectionRef());
  out->SetMetadata(first->GetMetadata());
  for (int b = 1; b <= bands; ++b) {
    GDALRasterBand* src = first->GetRasterBand(b);
    GDALRasterBand* dst = out->GetRasterBand(b);
    dst->SetDescription(src->GetDescription());
    int has_nodata = 0;
    const double nodata = src->GetNoDataValue(&has_nodata);
    if (has_nodata) dst->SetNoDataValue(nodata);
    dst->SetColorInterpretation(src->GetColorInterpretation());
  }
  GDALClose(first);
  const int size = GDALGetDataTypeSizeBytes(type);
  std::vector<std::uint8_t> strip;
  for (std::size_t k = 0; k < plan.tiles.size(); ++k) {
    GDALDataset* tile = GDALDataset::Open(files[k].c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
    const GridRegion& r = plan.tiles[k];
    if (tile == nullptr || tile->GetRasterXSize() != r.width ||
        tile->GetRasterYSize() != r.height || tile->GetRasterCount() != bands) {
      if (tile) GDALClose(tile);
      GDALClose(out);
      fail("{}: not tile {}'s {}x{} raster of {} bands", files[k], k, r.width, r.height, bands);
    }
    for (std::int64_t row = 0; row < r.height; row += 128) {
      const int rows = static_cast<int>(std::min<std::int64_t>(128, r.height - row));
      const int w = static_cast<int>(r.width);
      strip.resize(static_cast<std::size_t>(w) * rows * bands * size);
      const GSpacing pixel = static_cast<GSpacing>(bands) * size;
      const bool ok =
          tile->RasterIO(GF_Read, 0, static_cast<int>(row), w, rows, strip.data(), w, rows, type,
                         bands, nullptr, pixel, pixel * w, size, nullptr) == CE_None &&
          out->RasterIO(GF_Write, static_cast<int>(r.col), static_cast<int>(r.row + row), w, rows,
                        strip.data(), w, rows, type, bands, nullptr, pixel, pixel * w, size,
                        nullptr) == CE_None;
      if (!ok) {
        GDALClose(tile);
        GDALClose(out);
        fail("{}: copying tile {} failed ({})", path.string(), k, CPLGetLastErrorMsg());
      }
    }
    GDALClose(tile);
  }
  GDALClose(out);
}

}  // namespace

void mosaic_product(const SemPlan& plan, const std::filesystem::path& dir,
                    const std::string& product, const std::filesystem::path& output,
                    Compression compression) {
  std::vector<std::string> files;
  for (std::size_t k = 0; k < plan.tiles.size(); ++k) {
    if (!tile_complete(plan, dir, k))
      fail(
          "{}: tile {} of {} is missing or incomplete ({}): run `umbra sem --plan PLAN --tile "
          "{}`",
          dir.string(), k, plan.tiles.size(), tile_product_path(dir, k, product).string(), k);
    files.push_back(std::filesystem::absolute(tile_product_path(dir, k, product)).string());
  }
  ensure_gdal_registered();
  if (output.extension() != ".vrt") {
    // One COG: the tiles into a GeoTIFF beside the output (a temporary file, removed at the end
    // or on a signal), then the COG from it.
    OutputFile staging(std::filesystem::path(output.string() + ".mosaic.tif"));
    copy_tiles_into_geotiff(plan, files, staging.temp_path(), compression);
    translate_to_geotiff(staging.temp_path(), output, true, compression);
    return;
  }
  std::vector<const char*> names;
  for (const auto& f : files) names.push_back(f.c_str());
  OutputFile file(output);
  CPLErrorReset();
  int usage_error = 0;
  GDALDatasetH mosaic = GDALBuildVRT(file.temp_path().c_str(), static_cast<int>(names.size()),
                                     nullptr, names.data(), nullptr, &usage_error);
  if (mosaic == nullptr)
    fail("{}: building the VRT failed ({})", output.string(), CPLGetLastErrorMsg());
  {
    // The tiles' own metadata (the SEM settings, the encoding) and band names, as the
    // one-process cube has them.
    GDALDataset* first =
        GDALDataset::Open(files.front().c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
    if (first == nullptr) fail("{}: cannot open", files.front());
    auto* m = GDALDataset::FromHandle(mosaic);
    m->SetMetadata(first->GetMetadata());
    for (int b = 1; b <= first->GetRasterCount() && b <= m->GetRasterCount(); ++b)
      m->GetRasterBand(b)->SetDescription(first->GetRasterBand(b)->GetDescription());
    GDALClose(first);
  }
  GDALClose(mosaic);
  file.commit();
}

}  // namespace umbra::raster

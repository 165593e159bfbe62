#include "raster/gdal_io.hpp"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <span>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"

namespace umbra::raster {
namespace {

std::string last_gdal_message() {
  const char* message = CPLGetLastErrorMsg();
  return (message != nullptr && *message != '\0') ? message : "no further detail from GDAL";
}

// GDAL options are NULL-terminated string lists; this keeps them alive and freed.
class StringList {
 public:
  ~StringList() { CSLDestroy(list_); }
  void set(const char* key, const std::string& value) {
    list_ = CSLSetNameValue(list_, key, value.c_str());
  }
  void add(const std::string& item) { list_ = CSLAddString(list_, item.c_str()); }
  char** get() { return list_; }

 private:
  char** list_ = nullptr;
};

std::string utm_suggestion(double lon, double lat) {
  if (!std::isfinite(lon) || !std::isfinite(lat) || std::fabs(lat) > 84.0)
    return "EPSG:<a projected CRS in metres>";
  const int zone = static_cast<int>(std::floor((lon + 180.0) / 6.0)) + 1;
  return fmt::format("EPSG:{}", (lat >= 0 ? 32600 : 32700) + std::clamp(zone, 1, 60));
}

}  // namespace

void ensure_gdal_registered() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(CPLQuietErrorHandler);  // GDAL's messages are folded into ours
    // GDAL's default block cache is 5 % of RAM and keeps written blocks: bound it so that bulk
    // runs stay bounded by their tile size, unless the user chose a size.
    if (CPLGetConfigOption("GDAL_CACHEMAX", nullptr) == nullptr) GDALSetCacheMax64(64ll << 20);
    // Reading must not write: no .aux.xml side-cars beside inputs (a VRT's sources included).
    // umbra's own GeoTIFFs keep their metadata inside the file.
    if (CPLGetConfigOption("GDAL_PAM_ENABLED", nullptr) == nullptr)
      CPLSetConfigOption("GDAL_PAM_ENABLED", "NO");
  });
}

void check_metric_north_up(const std::filesystem::path& path, const double gt[6],
                           const std::string& crs_wkt) {
  const std::string name = path.string();
  if (gt[2] != 0.0 || gt[4] != 0.0)
    fail(
        "{}: rotated geotransform (terms {}, {}); umbra needs a north-up grid: gdalwarp {} "
        "north_up.tif",
        name, gt[2], gt[4], name);
  if (gt[1] <= 0.0 || gt[5] >= 0.0)
    fail(
        "{}: geotransform cell size ({}, {}) is not north-up (x growing east, y falling "
        "south); fix it with gdalwarp {} north_up.tif",
        name, gt[1], gt[5], name);
  if (crs_wkt.empty()) {
    log::warn("{}: no CRS; assuming cell sizes and heights are in metres", name);
    return;
  }
  OGRSpatialReference srs;
  if (srs.importFromWkt(crs_wkt.c_str()) != OGRERR_NONE)
    fail("{}: the CRS could not be parsed ({})", name, last_gdal_message());
  if (srs.IsGeographic()) {
    const double lon = gt[0] + gt[1] * 0.5, lat = gt[3] + gt[5] * 0.5;
    fail(
        "{}: geographic CRS (cell size in degrees); reproject to a projected CRS in metres, "
        "e.g. gdalwarp -t_srs {} -r bilinear {} projected.tif",
        name, utm_suggestion(lon, lat), name);
  }
  const char* unit = nullptr;
  const double metres_per_unit = srs.GetLinearUnits(&unit);
  if (std::fabs(metres_per_unit - 1.0) > 1e-9)
    fail(
        "{}: linear unit is '{}' ({} m); umbra works in metres: gdalwarp -t_srs <CRS in "
        "metres> {} metric.tif (and convert heights to metres)",
        name, unit != nullptr ? unit : "?", metres_per_unit, name);
}

RasterSource RasterSource::open(const std::filesystem::path& path, GridCheck check) {
  ensure_gdal_registered();
  const std::string name = path.string();
  if (!std::filesystem::exists(path)) fail("{}: no such file", name);
  CPLErrorReset();
  auto* dataset = static_cast<GDALDataset*>(
      GDALOpenEx(name.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  if (dataset == nullptr) fail("{}: not a raster GDAL can read ({})", name, last_gdal_message());
  RasterSource source;
  source.path_ = path;
  source.dataset_ = dataset;
  if (dataset->GetRasterCount() < 1) fail("{}: the file holds no raster band", name);
  double gt[6] = {0, 1, 0, 0, 0, -1};
  const bool has_transform = dataset->GetGeoTransform(gt) == CE_None;
  const char* wkt = dataset->GetProjectionRef();
  source.georef_.crs_wkt = wkt != nullptr ? wkt : "";
  source.georef_.width = dataset->GetRasterXSize();
  source.georef_.height = dataset->GetRasterYSize();
  if (check == GridCheck::metric_north_up) {
    if (!has_transform)
      fail(
          "{}: no geotransform: umbra needs a georeferenced north-up grid (assign one with "
          "gdal_translate -a_ullr ... -a_srs ...)",
          name);
    check_metric_north_up(path, gt, source.georef_.crs_wkt);
  } else if (gt[2] != 0.0 || gt[4] != 0.0 || gt[1] <= 0.0 || gt[5] >= 0.0) {
    fail(
        "{}: rotated or flipped geotransform; umbra needs a north-up grid: gdalwarp {} "
        "north_up.tif",
        name, name);
  }
  source.georef_.transform = {gt[0], gt[1], gt[3], -gt[5]};
  return source;
}

RasterSource::~RasterSource() {
  if (dataset_ != nullptr) GDALClose(dataset_);
}
RasterSource::RasterSource(RasterSource&& other) noexcept
    : path_(std::move(other.path_)),
      dataset_(other.dataset_),
      georef_(std::move(other.georef_)),
      min_max_(std::move(other.min_max_)) {
  other.dataset_ = nullptr;
}
RasterSource& RasterSource::operator=(RasterSource&& other) noexcept {
  std::swap(path_, other.path_);
  std::swap(dataset_, other.dataset_);
  std::swap(georef_, other.georef_);
  std::swap(min_max_, other.min_max_);
  return *this;
}

int RasterSource::band_count() const { return dataset_->GetRasterCount(); }

std::optional<double> RasterSource::nodata(int band) const {
  int has = 0;
  const double value = dataset_->GetRasterBand(band)->GetNoDataValue(&has);
  return has != 0 ? std::optional<double>(value) : std::nullopt;
}

std::string RasterSource::data_type_name(int band) const {
  return GDALGetDataTypeName(dataset_->GetRasterBand(band)->GetRasterDataType());
}

std::map<std::string, std::string> RasterSource::metadata() const {
  std::map<std::string, std::string> result;
  char** list = dataset_->GetMetadata();
  for (int i = 0; list != nullptr && list[i] != nullptr; ++i) {
    char* key = nullptr;
    const char* value = CPLParseNameValue(list[i], &key);
    if (key != nullptr && value != nullptr) result[key] = value;
    CPLFree(key);
  }
  return result;
}

Raster<float> RasterSource::read_window(std::int64_t row, std::int64_t col, std::int64_t width,
                                        std::int64_t height, int band) const {
  if (band < 1 || band > band_count())
    fail("{}: band {} requested, the file has {}", path_.string(), band, band_count());
  Georef georef{width, height, georef_.transform.window(row, col), georef_.crs_wkt};
  const std::optional<double> nodata_value = nodata(band);
  Raster<float> out(georef, nodata_value, 0.0f);
  CPLErrorReset();
  if (dataset_->GetRasterBand(band)->RasterIO(
          GF_Read, static_cast<int>(col), static_cast<int>(row), static_cast<int>(width),
          static_cast<int>(height), out.data.data(), static_cast<int>(width),
          static_cast<int>(height), GDT_Float32, 0, 0, nullptr) != CE_None)
    fail("{}: read failed in band {} at rows {}..{} ({}); the file may be truncated",
         path_.string(), band, row, row + height - 1, last_gdal_message());
  // Compare in float: that is how the nodata value reads back from a float band.
  const float nd =
      nodata_value ? static_cast<float>(*nodata_value) : std::numeric_limits<float>::quiet_NaN();
  std::int64_t infinite = 0;
  for (float& h : out.data) {
    if (std::isinf(h) && h != nd) {
      ++infinite;
      h = std::numeric_limits<float>::quiet_NaN();  // one +inf cell would make 90° masks
    }
    if (h == nd) h = std::numeric_limits<float>::quiet_NaN();
  }
  if (infinite > 0 && !warned_infinite_.exchange(true))
    log::warn("{}: {} infinite values in band {} rows {}..{} are treated as nodata", path_.string(),
              infinite, band, row, row + height - 1);
  out.nodata = std::numeric_limits<float>::quiet_NaN();
  return out;
}

std::vector<float> RasterSource::read_window_all_bands(std::int64_t row, std::int64_t col,
                                                       std::int64_t width,
                                                       std::int64_t height) const {
  const int bands = band_count();
  std::vector<float> out(static_cast<std::size_t>(width * height * bands));
  CPLErrorReset();
  if (dataset_->RasterIO(
          GF_Read, static_cast<int>(col), static_cast<int>(row), static_cast<int>(width),
          static_cast<int>(height), out.data(), static_cast<int>(width), static_cast<int>(height),
          GDT_Float32, bands, nullptr, static_cast<GSpacing>(sizeof(float)) * bands,
          static_cast<GSpacing>(sizeof(float)) * bands * width, sizeof(float), nullptr) != CE_None)
    fail("{}: read failed at rows {}..{} ({}); the file may be truncated", path_.string(), row,
         row + height - 1, last_gdal_message());
  return out;
}

std::pair<double, double> RasterSource::min_max(int band) const {
  if (const auto known = min_max_.find(band); known != min_max_.end()) return known->second;
  double range[2] = {0, 0};
  CPLErrorReset();
  const CPLErr status = GDALComputeRasterMinMax(dataset_->GetRasterBand(band), FALSE, range);
  const std::string message = CPLGetLastErrorType() == CE_Failure ? last_gdal_message() : "";
  if (status != CE_None || !message.empty() || std::isnan(range[0])) {
    if (message.empty() || message.find("no valid pixels") != std::string::npos)
      fail("{}: band {} has no valid cell (every cell is nodata)", path_.string(), band);
    fail("{}: band {} could not be read ({}); the file may be truncated or damaged", path_.string(),
         band, message);
  }
  if (std::isinf(range[0]) || std::isinf(range[1])) return min_max_[band] = finite_min_max(band);
  return min_max_[band] = {range[0], range[1]};
}

namespace {

// Folds a strip of values into [lo, hi], skipping NaN and nodata, counting infinities apart.
struct FiniteRange {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  std::uint64_t infinite = 0;
  void add(std::span<const float> values, float nodata_value) {
    for (float v : values) {
      if (std::isnan(v) || v == nodata_value) continue;
      if (std::isinf(v)) {
        ++infinite;
        continue;
      }
      lo = std::min(lo, static_cast<double>(v));
      hi = std::max(hi, static_cast<double>(v));
    }
  }
  bool empty() const { return !std::isfinite(lo); }
};

float nodata_as_float(const std::optional<double>& nd) {
  return nd ? static_cast<float>(*nd) : std::numeric_limits<float>::quiet_NaN();
}

}  // namespace

std::pair<double, double> RasterSource::finite_min_max(int band) const {
  FiniteRange range;
  const float nodata_value = nodata_as_float(nodata(band));
  constexpr std::int64_t kStrip = 256;
  for (std::int64_t row = 0; row < georef_.height; row += kStrip) {
    const std::int64_t rows = std::min(kStrip, georef_.height - row);
    std::vector<float> strip(static_cast<std::size_t>(rows * georef_.width));
    if (dataset_->GetRasterBand(band)->RasterIO(
            GF_Read, 0, static_cast<int>(row), static_cast<int>(georef_.width),
            static_cast<int>(rows), strip.data(), static_cast<int>(georef_.width),
            static_cast<int>(rows), GDT_Float32, 0, 0, nullptr) != CE_None)
      fail("{}: read failed in band {} at rows {}..{} ({}); the file may be truncated",
           path_.string(), band, row, row + rows - 1, last_gdal_message());
    range.add(strip, nodata_value);
  }
  warned_infinite_ = true;
  log::warn("{}: {} infinite values in band {} are treated as nodata", path_.string(),
            range.infinite, band);
  if (range.empty())
    fail("{}: band {} has no valid cell (every cell is nodata or infinite)", path_.string(), band);
  return {range.lo, range.hi};
}

std::optional<std::pair<double, double>> RasterSource::min_max_all_bands() const {
  const float nodata_value = nodata_as_float(nodata(1));
  FiniteRange range;
  constexpr std::int64_t kStrip = 128;
  for (std::int64_t row = 0; row < georef_.height; row += kStrip) {
    const std::int64_t rows = std::min(kStrip, georef_.height - row);
    range.add(read_window_all_bands(row, 0, georef_.width, rows), nodata_value);
  }
  if (range.empty()) return std::nullopt;
  return std::make_pair(range.lo, range.hi);
}

Compression parse_compression(const std::string& name) {
  if (name == "deflate") return Compression::deflate;
  if (name == "zstd") return Compression::zstd;
  fail("--compress '{}' is unknown (expected deflate or zstd)", name);
}

GeoTiffWriter::GeoTiffWriter(const std::filesystem::path& path, const Georef& georef, int bands,
                             PixelType type, std::optional<double> nodata, Compression compression)
    : file_(path), bands_(bands), type_(type) {
  ensure_gdal_registered();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  StringList options;
  // A multi-band cube is pixel-interleaved (a cell's whole mask is one read) in 128 x 128 blocks
  // of every band, compressed fast: measured on the 360-band demo cube, DEFLATE level 1 writes
  // 3x faster than level 6 for 15 % more bytes, and no predictor is smaller than horizontal
  // differencing across interleaved bands. Bulk SEM encodes on its writer thread beside the
  // kernel, so GDAL's own compression threads would only compete for the same cores.
  const bool cube = bands > 1;
  options.set("TILED", "YES");
  options.set("BLOCKXSIZE", cube ? "128" : "256");
  options.set("BLOCKYSIZE", cube ? "128" : "256");
  options.set("INTERLEAVE", cube ? "PIXEL" : "BAND");
  options.set("COMPRESS", compression == Compression::zstd ? "ZSTD" : "DEFLATE");
  if (cube) {
    options.set(compression == Compression::zstd ? "ZSTD_LEVEL" : "ZLEVEL", "1");
  } else {
    options.set("PREDICTOR", type == PixelType::float32 ? "3" : "2");
  }
  options.set("BIGTIFF", "IF_SAFER");
  CPLErrorReset();
  dataset_ = driver->Create(file_.temp_path().c_str(), static_cast<int>(georef.width),
                            static_cast<int>(georef.height), bands,
                            type == PixelType::uint8 ? GDT_Byte : GDT_Float32, options.get());
  if (dataset_ == nullptr)
    fail("{}: cannot create GeoTIFF ({})", path.string(), last_gdal_message());
  double gt[6];
  georef.transform.to_gdal(gt);
  dataset_->SetGeoTransform(gt);
  if (!georef.crs_wkt.empty()) dataset_->SetProjection(georef.crs_wkt.c_str());
  if (nodata)
    for (int b = 1; b <= bands; ++b) dataset_->GetRasterBand(b)->SetNoDataValue(*nodata);
}

GeoTiffWriter::~GeoTiffWriter() {
  if (dataset_ == nullptr) return;
  // Not committed: an error is unwinding. Close without flushing the remaining (empty) tiles;
  // OutputFile then removes the temporary file.
  dataset_->MarkSuppressOnClose();
  GDALClose(dataset_);
}

void GeoTiffWriter::set_metadata(const std::string& key, const std::string& value) {
  dataset_->SetMetadataItem(key.c_str(), value.c_str());
}

void GeoTiffWriter::set_band_description(int band, const std::string& text) {
  dataset_->GetRasterBand(band)->SetDescription(text.c_str());
}

void GeoTiffWriter::write_window(std::int64_t row, std::int64_t col, std::int64_t width,
                                 std::int64_t height, const void* pixels) {
  const GDALDataType gdal_type = type_ == PixelType::uint8 ? GDT_Byte : GDT_Float32;
  const GSpacing size = type_ == PixelType::uint8 ? 1 : 4;
  CPLErrorReset();
  if (dataset_->RasterIO(GF_Write, static_cast<int>(col), static_cast<int>(row),
                         static_cast<int>(width), static_cast<int>(height),
                         const_cast<void*>(pixels), static_cast<int>(width),
                         static_cast<int>(height), gdal_type, bands_, nullptr, size * bands_,
                         size * bands_ * width, size, nullptr) != CE_None)
    fail("{}: write failed at rows {}..{} ({}); is the disk full?", file_.target().string(), row,
         row + height - 1, last_gdal_message());
  dataset_->FlushCache(false);  // encode now, beside the kernel, not all at the end
  if (CPLGetLastErrorType() == CE_Failure)
    fail("{}: write failed at rows {}..{} ({}); is the disk full?", file_.target().string(), row,
         row + height - 1, last_gdal_message());
}

void GeoTiffWriter::commit() {
  CPLErrorReset();
  GDALClose(dataset_);  // flushes; GDAL 3.6 reports failure only through the error state
  dataset_ = nullptr;
  if (CPLGetLastErrorType() == CE_Failure)
    fail("{}: finishing the GeoTIFF failed ({})", file_.target().string(), last_gdal_message());
  file_.commit();
}

void write_geotiff(const std::filesystem::path& path, const Raster<float>& raster,
                   Compression compression) {
  std::optional<double> nodata = raster.nodata;
  std::vector<float> pixels = raster.data;
  if (nodata && std::isnan(*nodata)) {
    // NaN nodata confuses some readers; store a conventional value instead.
    constexpr float kNodata = -9999.0f;
    for (float& v : pixels)
      if (std::isnan(v)) v = kNodata;
    nodata = kNodata;
  }
  GeoTiffWriter writer(path, raster.georef, 1, PixelType::float32, nodata, compression);
  writer.write_window(0, 0, raster.width(), raster.height(), pixels.data());
  writer.commit();
}

void write_png(const std::filesystem::path& path, int width, int height, int channels,
               const std::uint8_t* pixels) {
  ensure_gdal_registered();
  if (channels != 3 && channels != 4) fail("internal: PNG needs 3 or 4 channels, not {}", channels);
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* png = GetGDALDriverManager()->GetDriverByName("PNG");
  GDALDataset* image = mem->Create("", width, height, channels, GDT_Byte, nullptr);
  const GSpacing pixel = channels, line = static_cast<GSpacing>(channels) * width;
  if (image->RasterIO(GF_Write, 0, 0, width, height, const_cast<std::uint8_t*>(pixels), width,
                      height, GDT_Byte, channels, nullptr, pixel, line, 1, nullptr) != CE_None) {
    GDALClose(image);
    fail("{}: could not build the PNG image ({})", path.string(), last_gdal_message());
  }
  OutputFile file(path);
  CPLErrorReset();
  GDALDataset* out =
      png->CreateCopy(file.temp_path().c_str(), image, FALSE, nullptr, nullptr, nullptr);
  GDALClose(image);
  if (out == nullptr) fail("{}: could not write the PNG ({})", path.string(), last_gdal_message());
  GDALClose(out);
  if (CPLGetLastErrorType() == CE_Failure)
    fail("{}: could not write the PNG ({})", path.string(), last_gdal_message());
  file.commit();
}

void translate_to_geotiff(const std::filesystem::path& input, const std::filesystem::path& output,
                          bool cog, Compression compression) {
  ensure_gdal_registered();
  RasterSource source = RasterSource::open(input, GridCheck::any);
  OutputFile file(output);
  StringList args;
  args.add("-of");
  args.add(cog ? "COG" : "GTiff");
  args.add("-co");
  args.add(std::string("COMPRESS=") + (compression == Compression::zstd ? "ZSTD" : "DEFLATE"));
  if (!cog) {
    for (const char* option : {"TILED=YES", "BIGTIFF=IF_SAFER"}) {
      args.add("-co");
      args.add(option);
    }
  } else if (source.band_count() > kCogOverviewMaxBands) {
    // GDAL's overview pass over hundreds of pixel-interleaved bands takes minutes where the copy
    // takes seconds (Bilbao's 360-band cube: over 5 min against 17 s), and nobody zooms out of
    // a cube's azimuth bands: a cube's COG has no overviews.
    args.add("-co");
    args.add("OVERVIEWS=NONE");
  }
  GDALTranslateOptions* options = GDALTranslateOptionsNew(args.get(), nullptr);
  CPLErrorReset();
  auto* src = static_cast<GDALDatasetH>(
      GDALOpenEx(input.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  int usage_error = 0;
  GDALDatasetH out = GDALTranslate(file.temp_path().c_str(), src, options, &usage_error);
  GDALTranslateOptionsFree(options);
  GDALClose(src);
  if (out == nullptr)
    fail("{}: conversion to {} failed ({})", output.string(), cog ? "COG" : "GeoTIFF",
         last_gdal_message());
  GDALClose(out);
  if (CPLGetLastErrorType() == CE_Failure)
    fail("{}: writing failed ({})", output.string(), last_gdal_message());
  file.commit();
}

std::optional<int> crs_epsg_code(const std::string& wkt) {
  if (wkt.empty()) return std::nullopt;
  OGRSpatialReference srs;
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const OGRErr parsed = srs.SetFromUserInput(wkt.c_str());
  CPLPopErrorHandler();
  const char* authority = parsed == OGRERR_NONE ? srs.GetAuthorityName(nullptr) : nullptr;
  const char* code = authority != nullptr ? srs.GetAuthorityCode(nullptr) : nullptr;
  if (code == nullptr || std::string(authority) != "EPSG") return std::nullopt;
  return std::atoi(code);
}

void require_frame_crs(const std::filesystem::path& path, const std::string& crs_wkt,
                       const std::string& frame_wkt, const std::string& frame_what) {
  const auto code = crs_epsg_code(crs_wkt), frame = crs_epsg_code(frame_wkt);
  if (code && frame && *code != *frame)
    fail("{}: the DTM is in EPSG:{}, {} in EPSG:{}; reproject the DTM (gdalwarp -t_srs EPSG:{})",
         path.string(), *code, frame_what, *frame, *frame);
}

std::string crs_name(const std::string& wkt) {
  if (wkt.empty()) return "none";
  OGRSpatialReference srs;
  // WKT, or a definition a user types (EPSG:n): GDAL's user-input parser reads both, quietly.
  CPLPushErrorHandler(CPLQuietErrorHandler);
  const OGRErr parsed = srs.SetFromUserInput(wkt.c_str());
  CPLPopErrorHandler();
  if (parsed != OGRERR_NONE) return "unparsed";
  const char* name = srs.GetName();
  const char* authority = srs.GetAuthorityName(nullptr);
  const char* code = srs.GetAuthorityCode(nullptr);
  std::string text = name != nullptr ? name : "unnamed";
  if (authority != nullptr && code != nullptr) text += fmt::format(" ({}:{})", authority, code);
  return text;
}

std::string crs_linear_unit(const std::string& wkt) {
  if (wkt.empty()) return "unknown";
  OGRSpatialReference srs;
  if (srs.importFromWkt(wkt.c_str()) != OGRERR_NONE) return "unknown";
  if (srs.IsGeographic()) return "deg";
  const char* name = nullptr;
  const double to_metre = srs.GetLinearUnits(&name);
  if (std::fabs(to_metre - 1.0) < 1e-12) return "m";
  return name != nullptr ? std::string(name) : fmt::format("{:g} m", to_metre);
}

}  // namespace umbra::raster

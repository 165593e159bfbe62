#pragma once
// GDAL at the edge: reading any single-band raster GDAL opens, writing tiled compressed
// GeoTIFFs. Nothing beyond raster/ sees a GDAL type.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "core/output_file.hpp"
#include "raster/raster.hpp"

class GDALDataset;

namespace umbra::raster {

void ensure_gdal_registered();

// What a DSM must satisfy before any metric computation runs on it.
enum class GridCheck {
  any,             // only north-up
  metric_north_up  // north-up and a projected CRS in metres (or none, with a warning)
};

class RasterSource {
 public:
  // Throws umbra::Error with one line naming the file when it cannot be used.
  static RasterSource open(const std::filesystem::path& path, GridCheck check);
  ~RasterSource();
  RasterSource(RasterSource&&) noexcept;
  RasterSource& operator=(RasterSource&&) noexcept;

  const std::filesystem::path& path() const { return path_; }
  const Georef& georef() const { return georef_; }
  int band_count() const;
  std::optional<double> nodata(int band = 1) const;
  std::string data_type_name(int band = 1) const;
  std::map<std::string, std::string> metadata() const;

  // Window of band `band` as float, nodata (and NaN) as NaN.
  Raster<float> read_window(std::int64_t row, std::int64_t col, std::int64_t width,
                            std::int64_t height, int band = 1) const;
  Raster<float> read_all(int band = 1) const {
    return read_window(0, 0, georef_.width, georef_.height, band);
  }
  // Pixel-interleaved window of every band (bands fastest), raw values as float.
  std::vector<float> read_window_all_bands(std::int64_t row, std::int64_t col, std::int64_t width,
                                           std::int64_t height) const;
  // Exact minimum and maximum over valid cells; throws when every cell is nodata. One pass over
  // the band, remembered for later calls.
  std::pair<double, double> min_max(int band = 1) const;
  // The same over every band in one pass (strips of whole rows, all bands at once: fast on
  // pixel-interleaved cubes); nullopt when every value is nodata.
  std::optional<std::pair<double, double>> min_max_all_bands() const;

 private:
  RasterSource() = default;
  std::filesystem::path path_;
  GDALDataset* dataset_ = nullptr;
  Georef georef_;
  std::pair<double, double> finite_min_max(int band) const;  // a band holding ±inf
  mutable std::map<int, std::pair<double, double>> min_max_;
  mutable std::atomic<bool> warned_infinite_{false};
};

// "ETRS89 / UTM zone 33N (EPSG:25833)" from WKT or a user definition (EPSG:n); "none" without
// a CRS.
std::string crs_name(const std::string& crs_wkt);
// The EPSG code of a CRS given as WKT or a user definition, when it has one.
std::optional<int> crs_epsg_code(const std::string& crs_wkt);
// Refuses a terrain raster `path` whose EPSG code differs from the work frame's (`frame_what`
// says what that frame is, e.g. "the DSM is"), naming the gdalwarp that fixes it.
void require_frame_crs(const std::filesystem::path& path, const std::string& crs_wkt,
                       const std::string& frame_wkt, const std::string& frame_what);
// The unit of the CRS's x and y: "m", "deg", "ft", ...; "unknown" without a CRS.
std::string crs_linear_unit(const std::string& crs_wkt);

// Reads the georeference of a raster and throws the one-line refusal for rotated grids and
// geographic or non-metric CRSs.
void check_metric_north_up(const std::filesystem::path& path, const double gdal_transform[6],
                           const std::string& crs_wkt);

enum class Compression { deflate, zstd };
Compression parse_compression(const std::string& name);

enum class PixelType { uint8, float32 };

// A tiled, compressed, pixel-interleaved GeoTIFF written window by window into a temporary
// file and renamed into place by commit().
class GeoTiffWriter {
 public:
  GeoTiffWriter(const std::filesystem::path& path, const Georef& georef, int bands, PixelType type,
                std::optional<double> nodata, Compression compression);
  ~GeoTiffWriter();
  GeoTiffWriter(const GeoTiffWriter&) = delete;
  GeoTiffWriter& operator=(const GeoTiffWriter&) = delete;

  void set_metadata(const std::string& key, const std::string& value);
  void set_band_description(int band, const std::string& text);
  // `pixels` holds width * height * bands values, bands fastest.
  void write_window(std::int64_t row, std::int64_t col, std::int64_t width, std::int64_t height,
                    const void* pixels);
  void commit();

 private:
  OutputFile file_;
  GDALDataset* dataset_ = nullptr;
  int bands_;
  PixelType type_;
};

void write_geotiff(const std::filesystem::path& path, const Raster<float>& raster,
                   Compression compression = Compression::deflate);

// An 8-bit RGB (3 channels) or RGBA (4) image, pixel-interleaved rows, as PNG via GDAL.
void write_png(const std::filesystem::path& path, int width, int height, int channels,
               const std::uint8_t* pixels);

// Copies any raster GDAL reads into a tiled GeoTIFF, or a Cloud Optimized GeoTIFF when `cog`.
// A COG of a raster with more bands than this (a SEM cube) is written without overviews.
inline constexpr int kCogOverviewMaxBands = 16;
void translate_to_geotiff(const std::filesystem::path& input, const std::filesystem::path& output,
                          bool cog, Compression compression);

}  // namespace umbra::raster

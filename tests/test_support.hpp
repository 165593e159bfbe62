#pragma once
// Helpers shared by the tests: synthetic DSMs and temporary files.
#include <gdal_priv.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "raster/gdal_io.hpp"
#include "raster/raster.hpp"

namespace umbra::test {

inline std::filesystem::path source_dir() { return UMBRA_SOURCE_DIR; }
inline std::filesystem::path data_dir() { return source_dir() / "data"; }
inline std::filesystem::path umbra_binary() { return UMBRA_BINARY; }

// A fresh empty folder per test, removed at the end.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// EPSG:3007 (SWEREF99 12 00), the bundled Gothenburg DSM's CRS.
std::string metric_crs_wkt();
// EPSG:4326 (WGS 84, geographic degrees).
std::string wgs84_wkt();
raster::Raster<float> flat_dsm(std::int64_t width, std::int64_t height, float height_m,
                               double cell_m = 1.0);
// Writes a raster as a GeoTIFF with the given raw GDAL geotransform and CRS.
void write_test_geotiff(const std::filesystem::path& path, const raster::Raster<float>& r,
                        const double gdal_transform[6], const std::string& crs_wkt,
                        std::optional<double> nodata = std::nullopt);
void write_test_geotiff(const std::filesystem::path& path, const raster::Raster<float>& r);
// Several rasters of one grid as the bands of one GeoTIFF (the first one's georef and CRS).
void write_test_geotiff(const std::filesystem::path& path,
                        const std::vector<raster::Raster<float>>& bands);

// The first `lines` lines of a text file, each ending in '\n' (for cutting samples short).
std::string head_of(const std::filesystem::path& path, int lines);

// Runs the umbra binary; returns the exit code and fills stdout/stderr.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
RunResult run_umbra(const std::string& arguments);
// The same for another program of the build (a bench tool).
RunResult run_binary(const std::filesystem::path& binary, const std::string& arguments);

// A file's bytes (empty when it cannot be read), and every file under a folder by relative path.
std::string file_bytes(const std::filesystem::path& path);
std::map<std::string, std::string> files_under(const std::filesystem::path& dir);

}  // namespace umbra::test

#include "tests/test_support.hpp"

#include <ogr_spatialref.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>

namespace umbra::test {

TempDir::TempDir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("umbra_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

namespace {
std::string epsg_wkt(int code) {
  OGRSpatialReference srs;
  srs.importFromEPSG(code);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  std::string text = wkt;
  CPLFree(wkt);
  return text;
}
}  // namespace

std::string metric_crs_wkt() { return epsg_wkt(3007); }
std::string wgs84_wkt() { return epsg_wkt(4326); }

raster::Raster<float> flat_dsm(std::int64_t width, std::int64_t height, float height_m,
                               double cell_m) {
  raster::Georef g{width, height, {150000.0, cell_m, 6400000.0, cell_m}, metric_crs_wkt()};
  return raster::Raster<float>(g, std::nullopt, height_m);
}

std::string head_of(const std::filesystem::path& path, int lines) {
  std::ifstream in(path);
  std::string out, line;
  for (int i = 0; i < lines && std::getline(in, line); ++i) out += line + "\n";
  return out;
}

void write_test_geotiff(const std::filesystem::path& path, const raster::Raster<float>& r,
                        const double gt_in[6], const std::string& crs_wkt,
                        std::optional<double> nodata) {
  raster::ensure_gdal_registered();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = driver->Create(path.c_str(), static_cast<int>(r.width()),
                                   static_cast<int>(r.height()), 1, GDT_Float32, nullptr);
  double gt[6];
  std::copy(gt_in, gt_in + 6, gt);
  ds->SetGeoTransform(gt);
  if (!crs_wkt.empty()) ds->SetProjection(crs_wkt.c_str());
  if (nodata) ds->GetRasterBand(1)->SetNoDataValue(*nodata);
  std::vector<float> pixels = r.data;
  if (ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, static_cast<int>(r.width()),
                                     static_cast<int>(r.height()), pixels.data(),
                                     static_cast<int>(r.width()), static_cast<int>(r.height()),
                                     GDT_Float32, 0, 0, nullptr) != CE_None)
    throw std::runtime_error("test raster write failed");
  GDALClose(ds);
}

void write_test_geotiff(const std::filesystem::path& path, const raster::Raster<float>& r) {
  double gt[6];
  r.georef.transform.to_gdal(gt);
  write_test_geotiff(path, r, gt, r.georef.crs_wkt, r.nodata);
}

void write_test_geotiff(const std::filesystem::path& path,
                        const std::vector<raster::Raster<float>>& bands) {
  raster::ensure_gdal_registered();
  const raster::Raster<float>& first = bands.at(0);
  const int w = static_cast<int>(first.width()), h = static_cast<int>(first.height());
  GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
      path.c_str(), w, h, static_cast<int>(bands.size()), GDT_Float32, nullptr);
  double gt[6];
  first.georef.transform.to_gdal(gt);
  ds->SetGeoTransform(gt);
  ds->SetProjection(first.georef.crs_wkt.c_str());
  for (std::size_t b = 0; b < bands.size(); ++b) {
    std::vector<float> pixels = bands[b].data;
    if (bands[b].width() != w || bands[b].height() != h ||
        ds->GetRasterBand(static_cast<int>(b + 1))
                ->RasterIO(GF_Write, 0, 0, w, h, pixels.data(), w, h, GDT_Float32, 0, 0, nullptr) !=
            CE_None)
      throw std::runtime_error("test raster write failed");
  }
  GDALClose(ds);
}

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::map<std::string, std::string> files_under(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), dir).string()] = file_bytes(e.path());
  return out;
}

RunResult run_umbra(const std::string& arguments) { return run_binary(umbra_binary(), arguments); }

RunResult run_binary(const std::filesystem::path& binary, const std::string& arguments) {
  TempDir dir;
  const auto out = dir / "stdout", err = dir / "stderr";
  const std::string command = binary.string() + " " + arguments + " >" + out.string() + " 2>" +
                              err.string() + " </dev/null";
  const int status = std::system(command.c_str());
  RunResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  result.out = slurp(out);
  result.err = slurp(err);
  return result;
}

}  // namespace umbra::test

// ---- backends (tests/test_backends.hpp)
#include "tests/test_backends.hpp"
#ifdef UMBRA_HAVE_VULKAN
#include "kernels/vulkan/gpu.hpp"
#endif

namespace umbra::test {

std::unique_ptr<kernels::Backend> open_backend(const std::string& name, std::string& why) {
  if (name != "vulkan") return kernels::make_backend(name);
#ifdef UMBRA_HAVE_VULKAN
  try {
    return kernels::make_backend(name);
  } catch (const kernels::gpu::Unavailable& e) {
    why = e.what();
    return nullptr;
  }
#else
  why = "this build has no Vulkan backend (UMBRA_VULKAN=OFF)";
  return nullptr;
#endif
}

}  // namespace umbra::test

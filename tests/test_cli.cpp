// The umbra command line: outputs, and bad input answered with one clear line and a non-zero
// exit, never a damaged output.
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "gnss/observation_binary.hpp"
#include "raster/gdal_io.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

const std::string kDsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();
const std::string kPoint = "147830,6398690";

int line_count(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n' ? 1 : 0;
  return lines;
}

// One line on stderr, starting "umbra: error:", containing `needle`, exit code 1.
void expect_clear_error(const std::string& args, const std::string& needle) {
  const auto r = test::run_umbra(args);
  EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.err;
  EXPECT_EQ(line_count(r.err), 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("umbra: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

// A flag outside its range: one line naming the flag, CLI11's non-zero usage exit code.
void expect_usage_error(const std::string& args, const std::string& needle) {
  const auto r = test::run_umbra(args);
  EXPECT_NE(r.exit_code, 0) << args;
  EXPECT_NE(r.exit_code, 1) << args << ": a usage error, not a run-time one";
  EXPECT_EQ(line_count(r.err), 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("umbra: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(Cli, PointCsvHasTheDocumentedHeaderAndOneRowPerAzimuth) {
  const auto r = test::run_umbra("sem " + kDsm + " --point " + kPoint + " --azimuth-step 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "point,x,y,azimuth_deg,elevation_deg,edge_reached");
  EXPECT_EQ(line_count(r.out), 1 + 180);
}

TEST(Cli, PointsFileAndJson) {
  test::TempDir dir;
  std::ofstream(dir / "p.csv")
      << "id,x,y,comment\nnorth,147830,6398690,a\nsouth,147760.2,6398600.7,b\n";
  const auto r = test::run_umbra("sem " + kDsm + " --points " + (dir / "p.csv").string() +
                                 " --json --azimuth-step 90 --max-distance 50");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  ASSERT_EQ(doc["points"].size(), 2u);
  EXPECT_EQ(doc["points"][0]["point"], "north");
  EXPECT_EQ(doc["points"][1]["elevation_deg"].size(), 4u);
  EXPECT_EQ(doc["max_distance_m"], 50.0);
}

TEST(Cli, JsonHorizonDistanceIsTheMaskingCheckpointsAndNullForTheSweep) {
  // The cell at that distance reproduces the mask: at azimuth 0 the ray runs up a column, so
  // it lies d rows north of the point (1 m cells).
  auto r = test::run_umbra("sem " + kDsm + " --point " + kPoint + " --json --azimuth-step 90");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto doc = nlohmann::json::parse(r.out);
  const auto& p = doc["points"][0];
  ASSERT_TRUE(p["horizon_distance_m"][0].is_number());
  const double d = p["horizon_distance_m"][0];
  EXPECT_EQ(d, std::round(d));
  const auto dsm = raster::RasterSource::open(kDsm, raster::GridCheck::metric_north_up).read_all();
  const auto row = p["row"].get<std::int64_t>(), col = p["col"].get<std::int64_t>();
  const double rise = dsm.at(row - static_cast<std::int64_t>(d), col) - dsm.at(row, col);
  EXPECT_NEAR(p["elevation_deg"][0].get<double>(), std::atan(rise / d) * 180.0 / M_PI, 1e-3);
  r = test::run_umbra("sem " + kDsm + " --point " + kPoint +
                      " --json --azimuth-step 90 --method sweep");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  doc = nlohmann::json::parse(r.out);
  for (int a = 0; a < 4; ++a) EXPECT_TRUE(doc["points"][0]["horizon_distance_m"][a].is_null());
}

TEST(Cli, BulkWritesCubeAndDerivedRasters) {
  test::TempDir dir;
  const auto r = test::run_umbra("-q sem " + kDsm + " --all -o " + (dir / "cube.tif").string() +
                                 " --svf " + (dir / "svf.tif").string() + " --azimuth-step 30 " +
                                 "--max-distance 60 --open-sky " + (dir / "open.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto info = test::run_umbra("info --json " + (dir / "cube.tif").string());
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto doc = nlohmann::json::parse(info.out);
  EXPECT_EQ(doc["bands"], 12);
  EXPECT_EQ(doc["sem_cube"]["azimuth_step_deg"], 30.0);
  EXPECT_EQ(doc["sem_cube"]["max_distance_m"], 60.0);
  EXPECT_EQ(doc["crs"], "SWEREF99 12 00 (EPSG:3007)");
  // The one-pass range over all bands equals the per-band ranges, in degrees.
  const auto cube = raster::RasterSource::open(dir / "cube.tif", raster::GridCheck::any);
  double cube_lo = 1e9, cube_hi = -1e9;
  for (int b = 1; b <= 12; ++b) {
    const auto [l, h] = cube.min_max(b);
    cube_lo = std::min(cube_lo, l * 0.5);
    cube_hi = std::max(cube_hi, h * 0.5);
  }
  EXPECT_DOUBLE_EQ(doc["value_range"][0].get<double>(), cube_lo);
  EXPECT_DOUBLE_EQ(doc["value_range"][1].get<double>(), cube_hi);
  EXPECT_GT(cube_hi, 30.0);
  const auto svf = raster::RasterSource::open(dir / "svf.tif", raster::GridCheck::any);
  const auto [lo, hi] = svf.min_max();
  EXPECT_GE(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  // No temporary files left behind.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
    ++files;
  }
  EXPECT_EQ(files, 3);
}

TEST(Cli, ConvertsCubeBandsPngsAndCsv) {
  test::TempDir dir;
  const auto cube = (dir / "cube.tif").string();
  ASSERT_EQ(
      test::run_umbra("-q sem " + kDsm + " --all -o " + cube + " --azimuth-step 45").exit_code, 0);
  EXPECT_EQ(test::run_umbra("convert " + cube + " " + (dir / "az90.tif").string() + " --azimuth 90")
                .exit_code,
            0);
  EXPECT_EQ(test::run_umbra("convert " + cube + " " + (dir / "az90.png").string() + " --azimuth 90")
                .exit_code,
            0);
  EXPECT_EQ(test::run_umbra("convert " + kDsm + " " + (dir / "dsm_cog.tif").string() + " --cog")
                .exit_code,
            0);
  const auto csv = test::run_umbra("convert " + cube + " - --point " + kPoint);
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(line_count(csv.out), 1 + 8);
  // The extracted band, the CSV and the cube's raw band agree at the point (degrees = 0.5 x).
  const auto band = raster::RasterSource::open(dir / "az90.tif", raster::GridCheck::any);
  EXPECT_EQ(band.georef().width, 234);
  const CellIndex cell = band.georef().transform.cell_at(147830, 6398690);
  const float az90 = band.read_window(cell.row, cell.col, 1, 1).data[0];
  std::istringstream rows(csv.out);
  std::string line;
  double csv_az90 = -1;
  while (std::getline(rows, line))
    if (line.find(",90,") != std::string::npos)
      csv_az90 = std::stod(line.substr(line.rfind(',', line.rfind(',') - 1) + 1));
  const auto raw = raster::RasterSource::open(cube, raster::GridCheck::any)
                       .read_window_all_bands(cell.row, cell.col, 1, 1);
  EXPECT_EQ(az90, raw[2] * 0.5f);
  EXPECT_EQ(csv_az90, az90);
  EXPECT_GT(az90, 0.0f);
  // The COG keeps the DSM's grid and values.
  const auto cog = raster::RasterSource::open(dir / "dsm_cog.tif", raster::GridCheck::any);
  const auto source = raster::RasterSource::open(kDsm, raster::GridCheck::any);
  EXPECT_EQ(cog.georef().width, source.georef().width);
  EXPECT_EQ(cog.min_max(), source.min_max());
  EXPECT_TRUE(std::filesystem::file_size(dir / "az90.png") > 1000);
  expect_clear_error("convert " + cube + " " + (dir / "x.tif").string() + " --azimuth 10",
                     "azimuth 10 deg is not in the cube");
}

// Band checksums of a GeoTIFF, via gdalinfo-independent GDAL calls.
std::vector<int> band_checksums(const std::filesystem::path& path) {
  raster::ensure_gdal_registered();
  auto* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  std::vector<int> sums;
  for (int b = 1; b <= ds->GetRasterCount(); ++b) {
    GDALRasterBand* band = ds->GetRasterBand(b);
    sums.push_back(GDALChecksumImage(band, 0, 0, band->GetXSize(), band->GetYSize()));
  }
  GDALClose(ds);
  return sums;
}

TEST(Cli, BulkResultsDoNotDependOnThreadsOrCompression) {
  test::TempDir dir;
  const std::string common = " sem " + kDsm + " --all --azimuth-step 20 -o ";
  ASSERT_EQ(test::run_umbra("-q --threads 1" + common + (dir / "t1.tif").string()).exit_code, 0);
  ASSERT_EQ(test::run_umbra("-q --threads 2" + common + (dir / "t2.tif").string() +
                            " --compress zstd --tile 64")
                .exit_code,
            0);
  const auto a = band_checksums(dir / "t1.tif"), b = band_checksums(dir / "t2.tif");
  ASSERT_EQ(a.size(), 18u);
  EXPECT_EQ(a, b);
}

// --method sweep under a --memory budget too small for every cell's masks sweeps strips of
// rows: the same cube and SVF, byte for byte, as the whole-DSM sweep; a budget below one strip
// is refused before any output exists.
TEST(Cli, SweepInStripsWithinTheMemoryBudgetGivesTheSameCube) {
  test::TempDir dir;
  const std::string bilbao = (test::data_dir() / "bilbao/BDSM.tif").string();
  const std::string common = "sem " + bilbao + " --all --method sweep --azimuth-step 30 ";
  auto r = test::run_umbra("-q " + common + "-o " + (dir / "whole.tif").string() + " --svf " +
                           (dir / "whole_svf.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 12 azimuths: 65 KB of masks per row (85 MB for the DSM); 64 MiB of program, 64 MiB of GDAL
  // cache, 10 MB of DSM and pyramid, 1 MB of tiles in flight: 150 MiB leaves 1 tile of rows.
  r = test::run_umbra(common + "--memory 150M -o " + (dir / "strips.tif").string() + " --svf " +
                      (dir / "strips_svf.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("--method sweep: strips of 128 rows"), std::string::npos) << r.err;
  EXPECT_EQ(band_checksums(dir / "whole.tif"), band_checksums(dir / "strips.tif"));
  EXPECT_EQ(band_checksums(dir / "whole_svf.tif"), band_checksums(dir / "strips_svf.tif"));
  r = test::run_umbra(common + "--memory 130M -o " + (dir / "refused.tif").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--method sweep needs about"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "refused.tif"));
}

TEST(Cli, SkyplotPng) {
  test::TempDir dir;
  const auto r = test::run_umbra("-q sem " + kDsm + " --point " + kPoint + " --skyplot " +
                                 (dir / "sky.png").string() + " -o " + (dir / "m.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(std::filesystem::file_size(dir / "sky.png"), 5000u);
}

// Whether `umbra --backend vulkan` can run here (lavapipe counts).
bool vulkan_device_here() {
  const auto r = test::run_umbra("devices --json");
  return r.exit_code == 0 && !nlohmann::json::parse(r.out).empty();
}

TEST(Cli, DevicesListsEveryVulkanDeviceWithItsLimits) {
  const auto r = test::run_umbra("devices --json");
  if (r.exit_code != 0) GTEST_SKIP() << r.err;  // a build or machine without Vulkan
  const auto doc = nlohmann::json::parse(r.out);
  int defaults = 0;
  for (const auto& d : doc) {
    EXPECT_FALSE(d["name"].get<std::string>().empty());
    EXPECT_GT(d["device_local_bytes"].get<std::uint64_t>(), 0u);
    EXPECT_GE(d["max_workgroup_invocations"].get<std::uint32_t>(), 128u);  // Vulkan's minimum
    defaults += d["default"].get<bool>() ? 1 : 0;
  }
  EXPECT_EQ(defaults, doc.empty() ? 0 : 1);
}

TEST(Cli, VulkanPointModeEqualsCpuByteForByte) {
  if (!vulkan_device_here()) GTEST_SKIP() << "no Vulkan device";
  const std::string args = "sem " + kDsm + " --point " + kPoint + " --azimuth-step 3 --json";
  const auto cpu = test::run_umbra("--backend cpu " + args);
  const auto vulkan = test::run_umbra("--backend vulkan " + args);
  ASSERT_EQ(vulkan.exit_code, 0) << vulkan.err;
  EXPECT_EQ(cpu.out, vulkan.out);
}

TEST(Cli, BenchTableAndJsonReportTimesThroughputAndParity) {
  const std::string args = "bench --size 64 --azimuth-step 30 --repeat 2 --warmup 0 --targets 0";
  const auto table = test::run_umbra("-q " + args + " --backends cpu");
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_NE(table.out.find("cell-az/s"), std::string::npos) << table.out;
  const auto r = test::run_umbra("-q " + args + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_EQ(doc["input"]["targets"].get<double>(), 64.0 * 64.0);
  ASSERT_GE(doc["results"].size(), 1u);
  for (const auto& result : doc["results"]) {
    const auto& sec = result["seconds"];
    EXPECT_EQ(result["cell_azimuths"].get<double>(), 64.0 * 64.0 * 12.0);
    EXPECT_LE(sec["min"].get<double>(), sec["median"].get<double>());
    EXPECT_LE(sec["median"].get<double>(), sec["max"].get<double>());
    EXPECT_NEAR(result["cell_azimuths_per_second"].get<double>(),
                64.0 * 64.0 * 12.0 / sec["median"].get<double>(),
                1e-6 * 64 * 64 * 12 / sec["median"].get<double>());
    EXPECT_TRUE(result["same_as_cpu"].get<bool>()) << result.dump();  // every backend, cpu too
  }
  EXPECT_EQ(doc["results"][0]["backend"], "cpu");
  EXPECT_EQ(doc["results"][0]["speedup_vs_cpu"].get<double>(), 1.0);
}

// Without --targets a probe sizes each backend's input to the --seconds budget: a 2000-cell
// city (4 M targets, minutes per run) is cut down so that the whole bench stays near the budget.
TEST(Cli, BenchWithoutTargetsStaysWithinItsTimeBudget) {
  const auto r = test::run_umbra(
      "-q bench --size 2000 --azimuth-step 2 --repeat 1 --warmup 0 --seconds 1 --backends cpu "
      "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  EXPECT_TRUE(doc["input"]["targets"].is_null());
  EXPECT_EQ(doc["seconds_budget"].get<double>(), 1.0);
  const auto reached = doc["results"][0]["targets"].get<double>();
  EXPECT_GE(reached, doc["input"]["checked_targets"].get<double>());
  EXPECT_LT(reached, 2000.0 * 2000.0);  // the whole city would take far longer than 1 s
}

TEST(CliBadInput, GpuMemoryThatIsNotASize) {
  expect_clear_error("--gpu-memory 12X sem " + kDsm + " --point " + kPoint, "--gpu-memory '12X'");
}

TEST(CliBadInput, VulkanDeviceOutOfRange) {
  if (!vulkan_device_here()) GTEST_SKIP() << "no Vulkan device";
  expect_clear_error("--backend vulkan --device 60 sem " + kDsm + " --point " + kPoint,
                     "--device 60");
}

TEST(CliBadInput, SweepOnVulkanNamesTheWayOut) {
  if (!vulkan_device_here()) GTEST_SKIP() << "no Vulkan device";
  expect_clear_error("--backend vulkan sem " + kDsm + " --point " + kPoint + " --method sweep",
                     "--method sweep runs on the cpu backend only");
}

const std::string kBerlinObs =
    (test::data_dir() / "gnss/smartloc_berlin/Berlin_Potsdamer_Platz.obs").string();
const std::string kBerlinNav = (test::data_dir() / "gnss/smartloc_berlin/brdc1580.16n").string();
const std::string kBerlinTruth = "3785108.11,899901.49,5037234.46";

TEST(Cli, ObsWritesTheObservationTableWithMissingRows) {
  test::TempDir dir;
  const auto out = dir / "obs.csv";
  const auto r = test::run_umbra("obs " + kBerlinObs + " --nav " + kBerlinNav + " --receiver " +
                                 kBerlinTruth + " --cutoff 10 -o " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,received");
  int rows = 0, missing = 0;
  while (std::getline(in, line)) {
    ++rows;
    std::stringstream s(line);
    std::string f[10];
    for (auto& x : f) std::getline(s, x, ',');
    EXPECT_EQ(f[0], "1900");
    EXPECT_EQ(f[2][0], 'G');
    EXPECT_EQ(f[9], f[5].empty() ? "0" : "1") << line;  // this log records every C/N0
    if (f[5].empty()) {
      ++missing;
      EXPECT_GE(std::stod(f[4]), 10.0) << line;
    }
  }
  EXPECT_GT(rows, 11000);
  EXPECT_GT(missing, 1000);
  const auto summary = test::run_umbra("-q obs " + kBerlinObs + " --nav " + kBerlinNav +
                                       " --receiver " + kBerlinTruth + " --cutoff 10 --summary");
  ASSERT_EQ(summary.exit_code, 0) << summary.err;
  EXPECT_NE(summary.out.find("epochs: 1375"), std::string::npos) << summary.out;
  EXPECT_NE(summary.out.find("GPS"), std::string::npos) << summary.out;
}

TEST(Cli, ObsReadsSmartlocsRawExportWithTheReceiverAtItsGroundTruth) {
  const std::string raw =
      (test::data_dir() / "gnss/smartloc_berlin/tu_chemnitz_berlin_1_raw.csv").string();
  const std::string nav = " --nav " + kBerlinNav + " --nav " +
                          (test::data_dir() / "gnss/smartloc_berlin/brdc1580.16g").string();
  auto r = test::run_umbra("-q obs " + raw + nav + " --summary");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 31 distinct GPSSecondsOfWeek; 308 GPS and 206 GLONASS rows (awk over the gnssId field; the
  // 31 SBAS rows have no orbits).
  EXPECT_NE(r.out.find("epochs: 31 "), std::string::npos) << r.out;
  const std::size_t gps = r.out.find("GPS "), glonass = r.out.find("GLONASS ");
  ASSERT_NE(gps, std::string::npos) << r.out;
  ASSERT_NE(glonass, std::string::npos) << r.out;
  EXPECT_NE(r.out.substr(gps, r.out.find('\n', gps) - gps).find(" 308 "), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.substr(glonass, r.out.find('\n', glonass) - glonass).find(" 206 "),
            std::string::npos)
      << r.out;
  r = test::run_umbra("-q obs " + raw + nav);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The first epoch's ground truth (52.504560220676 N, 13.3736577411555 E, 76.0046 m) in ECEF,
  // as gdaltransform EPSG:4979 -> EPSG:4978 gives it: 3785109.032, 899901.362, 5037233.785.
  const std::string first_row = r.out.substr(r.out.find('\n') + 1);
  EXPECT_EQ(first_row.rfind("1900,126641.500,G12,", 0), 0u) << first_row.substr(0, 80);
  EXPECT_NE(first_row.substr(0, first_row.find('\n')).find(",3785109.032,899901.362,5037233.785,1"),
            std::string::npos)
      << first_row.substr(0, 120);
  // The last epoch's GPS directions against RTKLIB's $SAT records of the same drive 4.9 s later
  // (data/gnss/rtklib_oracles: TOW 126653, its SPP position some 70 m on; printed to 0.1 deg):
  // a satellite moves under 0.01 deg/s, so they agree to 0.15 deg (azimuths below 80 deg up).
  std::map<std::string, std::pair<double, double>> rtklib;
  {
    std::ifstream in(test::data_dir() / "gnss/rtklib_oracles/smartloc_bpp_gps_spp.azel.csv");
    std::string line;
    while (std::getline(in, line)) {
      const auto f = csv::split_line(line);
      if (f.size() > 4 && f[1] == "126653.000") rtklib[f[2]] = {std::stod(f[3]), std::stod(f[4])};
    }
  }
  ASSERT_EQ(rtklib.size(), 9u);
  std::istringstream table(r.out);
  std::string row;
  int compared = 0;
  while (std::getline(table, row)) {
    const auto f = csv::split_line(row);
    if (f.size() < 5 || f[1] != "126648.100" || !rtklib.count(f[2])) continue;
    const auto [az, el] = rtklib.at(f[2]);
    EXPECT_NEAR(std::stod(f[4]), el, 0.15) << row;
    if (el < 80) {
      EXPECT_NEAR(std::stod(f[3]), az, 0.15) << row;
    }
    ++compared;
  }
  EXPECT_EQ(compared, 9);  // every satellite RTKLIB used, each received in that epoch
}

TEST(Cli, ObsWritesReceiversInTheCrsAsked) {
  const auto r = test::run_umbra("-q obs " + kBerlinObs + " --nav " + kBerlinNav + " --receiver " +
                                 kBerlinTruth + " --crs EPSG:25833");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "# receiver_crs=EPSG:25833");
  std::getline(in, line);
  EXPECT_EQ(line, "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_e,rx_n,rx_h,received");
  std::getline(in, line);
  std::stringstream s(line);
  std::string f[9];
  for (auto& x : f) std::getline(s, x, ',');
  // ETRS89 / UTM 33N of Potsdamer Platz (E 389510-389772, N 5818395-5818929 along the track).
  EXPECT_NEAR(std::stod(f[6]), 389640.0, 300.0) << line;
  EXPECT_NEAR(std::stod(f[7]), 5818660.0, 400.0) << line;
}

TEST(Cli, ObsBinaryTableHoldsTheSameRowsAsTheCsv) {
  test::TempDir dir;
  const std::string args =
      "-q obs " + kBerlinObs + " --nav " + kBerlinNav + " --receiver " + kBerlinTruth + " -o ";
  ASSERT_EQ(test::run_umbra(args + (dir / "t.csv").string()).exit_code, 0);
  ASSERT_EQ(test::run_umbra(args + (dir / "t.bin").string()).exit_code, 0);
  const auto csv = gnss::read_observation_table(dir / "t.csv");
  const auto bin = gnss::read_observation_table(dir / "t.bin");
  ASSERT_EQ(csv.size(), bin.size());
  for (std::size_t i = 0; i < csv.size(); ++i) {
    ASSERT_EQ(csv[i].sat, bin[i].sat);
    ASSERT_NEAR(csv[i].time, bin[i].time, 1e-3);
    ASSERT_NEAR(csv[i].el_deg, bin[i].el_deg, 0.005 + 1e-4);  // hundredths
    const double daz = std::fabs(csv[i].az_deg - bin[i].az_deg);
    ASSERT_LE(std::min(daz, 360.0 - daz), 0.005 + 1e-4);  // 359.9999 is stored as 0.00
    ASSERT_LT((csv[i].receiver - bin[i].receiver).norm(), 1e-3);
    ASSERT_EQ(csv[i].missing(), bin[i].missing());
    if (!csv[i].missing()) {
      ASSERT_NEAR(csv[i].cn0_dbhz, bin[i].cn0_dbhz, 0.005 + 1e-6);
    }
  }
  const auto bytes = std::filesystem::file_size(dir / "t.bin");
  EXPECT_LT(bytes, std::filesystem::file_size(dir / "t.csv") / 4);
  // A truncated binary table is refused with its place.
  std::filesystem::resize_file(dir / "t.bin", bytes - 7);
  EXPECT_THROW(gnss::read_observation_table(dir / "t.bin"), Error);
}

TEST(CliBadInput, ObsWithoutReceiverPositionSaysHowToGiveOne) {
  expect_clear_error("-q obs " + kBerlinObs + " --nav " + kBerlinNav, "--receiver X,Y,Z");
}

TEST(CliBadInput, ObsReceiverNotOnTheEarth) {
  expect_clear_error("obs " + kBerlinObs + " --nav " + kBerlinNav + " --receiver 1,2,3",
                     "not on its surface");
}

TEST(CliBadInput, ObsWithNavOfAnotherDay) {
  const std::string nav2010 = (test::data_dir() / "gnss/rtklib_testdata/brdc1820.10n").string();
  expect_clear_error("-q obs " + kBerlinObs + " --nav " + nav2010 + " --receiver " + kBerlinTruth,
                     "the orbits cover none of its");
}

TEST(CliBadInput, ObsWithoutOrbits) { expect_clear_error("obs " + kBerlinObs, "--nav"); }

TEST(CliBadInput, MissingFile) {
  expect_clear_error("sem /nonexistent.tif --point 1,2", "/nonexistent.tif: no such file");
}

TEST(CliBadInput, NotARaster) {
  test::TempDir dir;
  std::ofstream(dir / "junk.tif") << "this is not a GeoTIFF";
  expect_clear_error("sem " + (dir / "junk.tif").string() + " --point 1,2",
                     "not a raster GDAL can read");
}

TEST(CliBadInput, TruncatedRaster) {
  test::TempDir dir;
  const auto bytes = std::filesystem::file_size(test::data_dir() / "athens/DSM.tif");
  std::ifstream in(test::data_dir() / "athens/DSM.tif", std::ios::binary);
  std::string data(bytes / 2, '\0');
  in.read(data.data(), static_cast<std::streamsize>(data.size()));
  std::ofstream(dir / "cut.tif", std::ios::binary) << data;
  const auto r = test::run_umbra("sem " + (dir / "cut.tif").string() + " --all --svf " +
                                 (dir / "svf.tif").string());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(line_count(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("cut.tif"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "svf.tif"));
}

TEST(CliBadInput, RotatedGeotransform) {
  test::TempDir dir;
  const auto dsm = test::flat_dsm(20, 20, 1.0f);
  const double gt[6] = {150000, 1, 0.2, 6400000, 0.2, -1};
  test::write_test_geotiff(dir / "rot.tif", dsm, gt, test::metric_crs_wkt());
  expect_clear_error("sem " + (dir / "rot.tif").string() + " --point 150005,6399995", "gdalwarp");
}

TEST(CliBadInput, GeographicCrs) {
  test::TempDir dir;
  const auto dsm = test::flat_dsm(20, 20, 1.0f);
  const double gt[6] = {11.96, 0.0001, 0, 57.70, 0, -0.0001};
  test::write_test_geotiff(dir / "geo.tif", dsm, gt, test::wgs84_wkt());
  expect_clear_error("sem " + (dir / "geo.tif").string() + " --point 11.961,57.699",
                     "gdalwarp -t_srs EPSG:32632");
}

TEST(CliBadInput, AllNodata) {
  test::TempDir dir;
  auto dsm = test::flat_dsm(20, 20, -9999.0f);
  dsm.nodata = -9999.0;
  test::write_test_geotiff(dir / "empty.tif", dsm);
  expect_clear_error(
      "sem " + (dir / "empty.tif").string() + " --all --svf " + (dir / "svf.tif").string(),
      "no valid cell");
  EXPECT_FALSE(std::filesystem::exists(dir / "svf.tif"));
  expect_clear_error("sem " + (dir / "empty.tif").string() + " --point 150005,6399995",
                     "nodata cell");
}

TEST(CliBadInput, PointOutsideTheRaster) {
  expect_clear_error("sem " + kDsm + " --point 0,0", "lies outside the DSM");
}

TEST(CliBadInput, StepThatDoesNotDivide360) {
  expect_clear_error("sem " + kDsm + " --point " + kPoint + " --azimuth-step 7",
                     "does not divide 360");
}

TEST(CliBadInput, NegativeMaxDistance) {
  expect_usage_error("sem " + kDsm + " --point " + kPoint + " --max-distance -5",
                     "--max-distance: '-5' is outside 0.001 ..");
}

TEST(CliBadInput, BadPointsFileNamesTheLine) {
  test::TempDir dir;
  std::ofstream(dir / "p.csv") << "x,y\n147830,6398690\n147830,abc\n";
  expect_clear_error("sem " + kDsm + " --points " + (dir / "p.csv").string(), "p.csv:3:");
}

TEST(CliBadInput, ConflictingModes) {
  expect_clear_error("sem " + kDsm + " --point " + kPoint + " --svf x.tif", "bulk-mode outputs");
}

TEST(CliBadInput, FailedRunKeepsThePreviousOutput) {
  test::TempDir dir;
  const auto out = dir / "m.csv";
  std::ofstream(out) << "previous\n";
  expect_clear_error("sem " + kDsm + " --point 0,0 -o " + out.string(), "outside");
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "previous");
}

}  // namespace
}  // namespace umbra

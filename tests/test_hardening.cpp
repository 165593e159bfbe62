// The cases of the hostile trial (issue "Hardening from a hostile trial"): each lost data or gave
// a silently wrong answer before its fix. Every bad case must end in one clear line, a non-zero
// exit, and no damaged or leftover file.
#include <fcntl.h>
#include <fmt/format.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/output_file.hpp"
#include "core/printable.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/observation_binary.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/sp3.hpp"
#include "tests/test_support.hpp"

extern char** environ;

namespace umbra {
namespace {

const std::string kDsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();
const std::string kPoint = "147830,6398690";
const std::string kGeonetObs = (test::data_dir() / "gnss/rtklib_testdata/07590920.05o").string();
const std::string kGeonetNav = (test::data_dir() / "gnss/rtklib_testdata/07590920.05n").string();

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int lines_of(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

// One line on stderr naming `needle`, a non-zero exit and nothing on stdout.
void expect_refused(const test::RunResult& r, const std::string& needle) {
  EXPECT_NE(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_of(r.err), 1) << r.err;
  EXPECT_EQ(r.err.rfind("umbra: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "expected '" << needle << "' in " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out.substr(0, 200);
}

// Names of the hidden temporary files an output leaves behind (".NAME.PID-N.tmp...").
std::vector<std::string> temporaries_in(const std::filesystem::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name[0] == '.' && name.find(".tmp") != std::string::npos) found.push_back(name);
  }
  return found;
}

// ---- A1: an output that is an input

TEST(Hardening, AnOutputThatIsAnInputIsRefusedAndTheInputKept) {
  test::TempDir dir;
  const auto dsm = dir / "d.tif";
  std::filesystem::copy_file(kDsm, dsm);
  std::filesystem::create_hard_link(dsm, dir / "hard.tif");
  const auto rinex = dir / "b.obs";
  std::filesystem::copy_file(kGeonetObs, rinex);
  const std::string original = slurp(dsm), original_rinex = slurp(rinex);
  const std::string d = dsm.string();
  expect_refused(test::run_umbra("sem " + d + " --all --max-distance 20 -o " + d),
                 "is the same file as the input DSM");
  expect_refused(test::run_umbra("sem " + d + " --point " + kPoint + " -o " + d),
                 "is the same file as the input DSM");
  expect_refused(test::run_umbra("convert " + d + " " + (dir / "hard.tif").string()),
                 "is the same file as the input INPUT");
  // Through another spelling of the same path.
  expect_refused(
      test::run_umbra("sem " + d + " --all --max-distance 20 -o " + (dir / "." / "d.tif").string()),
      "refusing to overwrite an input");
  expect_refused(
      test::run_umbra("obs " + rinex.string() + " --nav " + kGeonetNav + " -o " + rinex.string()),
      "is the same file as the input INPUT");
  const auto cube = dir / "x.tif";
  expect_refused(test::run_umbra("sem " + d + " --all --max-distance 20 -o " + cube.string() +
                                 " --svf " + cube.string()),
                 "name the same file");
  EXPECT_EQ(slurp(dsm), original);
  EXPECT_EQ(slurp(rinex), original_rinex);
  EXPECT_FALSE(std::filesystem::exists(cube));
}

// ---- A2: special files

TEST(Hardening, FifoDeviceLinkAndStdoutOutputsAreWrittenNotReplaced) {
  test::TempDir dir;
  const auto fifo = dir / "f.csv";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::string received;
  std::thread reader([&] { received = slurp(fifo); });
  const auto r = test::run_umbra("sem " + kDsm + " --point " + kPoint + " -o " + fifo.string());
  reader.join();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(lines_of(received), 361);  // header + 360 azimuths came through the pipe
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  EXPECT_TRUE(temporaries_in(dir.path()).empty());

  const auto to_null = test::run_umbra("sem " + kDsm + " --point " + kPoint + " -o /dev/null");
  ASSERT_EQ(to_null.exit_code, 0) << to_null.err;
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/null"));

  // A link to a regular file: the file is replaced, the link stays a link.
  const auto target = dir / "target.csv", link = dir / "link.csv";
  std::ofstream(target) << "old\n";
  std::filesystem::create_symlink(target, link);
  ASSERT_EQ(
      test::run_umbra("sem " + kDsm + " --point " + kPoint + " -o " + link.string()).exit_code, 0);
  EXPECT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_EQ(lines_of(slurp(target)), 361);

  const auto dash = test::run_umbra("sem " + kDsm + " --point " + kPoint + " -o -");
  ASSERT_EQ(dash.exit_code, 0) << dash.err;
  EXPECT_EQ(lines_of(dash.out), 361);
  EXPECT_FALSE(std::filesystem::exists("-"));
  expect_refused(test::run_umbra("sem " + kDsm + " --all --max-distance 10 -o -"),
                 "-o -: a GeoTIFF or PNG output needs a regular file");
  expect_refused(test::run_umbra("sem " + kDsm + " --all --max-distance 10 --svf /dev/null"),
                 "--svf /dev/null: a GeoTIFF or PNG output needs a regular file");
}

// ---- A3: file names from data

TEST(Hardening, SkyplotNamesFromPointIdsStayInTheFolderAndNeverCollide) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "a/b");
  std::ofstream(dir / "p.csv") << "id,x,y\n/../../escaped,147830,6398690\n"
                                  "/../../escaped,147831,6398690\n..,147832,6398690\n";
  const auto r =
      test::run_umbra("-q sem " + kDsm + " --points " + (dir / "p.csv").string() + " -o " +
                      (dir / "m.csv").string() + " --skyplot " + (dir / "a/b/sky.png").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> written;
  for (const auto& e : std::filesystem::directory_iterator(dir / "a/b"))
    written.insert(e.path().filename().string());
  EXPECT_EQ(written, (std::set<std::string>{"sky__.__.__escaped.png", "sky__.__.__escaped_2.png",
                                            "sky__..png"}));
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir.path()))
    if (e.path().filename().string().find("escaped") != std::string::npos) {
      EXPECT_EQ(e.path().parent_path(), dir / "a/b");
    }
  EXPECT_EQ(safe_file_stem("a/../b\x1b"), "a_.__b_");
  EXPECT_EQ(safe_file_stem(""), "_");
}

// ---- A4: SP3 gaps

// The IGS final orbit of 2010-07-01 with the epochs between `from` and `to` (hours) removed.
std::filesystem::path sp3_without(const test::TempDir& dir, int from_h, int from_min, int to_h,
                                  int to_min) {
  std::ifstream in(test::data_dir() / "gnss/rtklib_testdata/igs15904.sp3");
  const auto out_path = dir / "gap.sp3";
  std::ofstream out(out_path);
  std::string line;
  bool skipping = false;
  while (std::getline(in, line)) {
    if (line.rfind("*  ", 0) == 0) {
      const int h = std::stoi(line.substr(14, 2)), m = std::stoi(line.substr(17, 2));
      const int at = h * 60 + m;
      skipping = at >= from_h * 60 + from_min && at <= to_h * 60 + to_min;
    }
    if (!skipping || line.rfind("EOF", 0) == 0) out << line << "\n";
  }
  return out_path;
}

TEST(Hardening, Sp3GapsAreNotBridgedAndBroadcastFillsThemWhenGiven) {
  using namespace gnss;
  test::TempDir dir;
  const Sp3 full = Sp3::read(test::data_dir() / "gnss/rtklib_testdata/igs15904.sp3");
  const SatId g05{System::gps, 5};
  const GpsSeconds day = full.epochs().front();
  // The trial's file: 02:00-21:45 removed; 8 epochs remain on each side, too few for the
  // 10-point window anywhere.
  const Sp3 wide = Sp3::read(sp3_without(dir, 2, 0, 21, 45));
  EXPECT_EQ(wide.epochs().size(), 16u);
  for (double h : {0.5, 1.0, 6.0, 12.0, 21.9, 23.0})
    EXPECT_FALSE(wide.position(g05, day + h * 3600.0)) << h << " h";

  // 10:15-11:45 removed: 10:00 and before, and 12:00 and after, are interpolated inside their
  // own runs; inside the gap there is no orbit.
  const Sp3 gap = Sp3::read(sp3_without(dir, 10, 15, 11, 45));
  EXPECT_DOUBLE_EQ(gap.nominal_interval_s(), 900.0);
  EXPECT_FALSE(gap.position(g05, day + 11.0 * 3600.0));
  EXPECT_FALSE(gap.position(g05, day + 10.01 * 3600.0));
  const auto at5 = gap.position(g05, day + 5.1 * 3600.0);
  ASSERT_TRUE(at5);
  EXPECT_EQ(*at5, *full.position(g05, day + 5.1 * 3600.0));  // the same window: the same bytes
  const auto at10 = gap.position(g05, day + 10.0 * 3600.0);  // a node: its tabulated value
  ASSERT_TRUE(at10);
  EXPECT_LT((*at10 - *full.at_epoch(g05, 40)).norm(), 1e-3);
  const auto at12 = gap.position(g05, day + 12.1 * 3600.0);  // a one-sided window
  ASSERT_TRUE(at12);
  EXPECT_LT((*at12 - *full.position(g05, day + 12.1 * 3600.0)).norm(), 0.05);

  auto broadcast = std::make_unique<BroadcastOrbits>();
  broadcast->add(read_rinex_nav(test::data_dir() / "gnss/rtklib_testdata/brdc1820.10n"));
  broadcast->finish();
  const auto expected = broadcast->position(g05, day + 11.0 * 3600.0);
  ASSERT_TRUE(expected);
  const OrbitsWithFallback both(std::make_unique<Sp3>(Sp3::read(sp3_without(dir, 10, 15, 11, 45))),
                                std::move(broadcast));
  EXPECT_EQ(*both.position(g05, day + 11.0 * 3600.0), *expected);
  EXPECT_EQ(*both.position(g05, day + 5.1 * 3600.0), *at5);
}

// ---- A5: plans too large for the machine

TEST(Hardening, AHugeRasterIsRefusedBeforeAnyPixelIsReadOrWritten) {
  test::TempDir dir;
  raster::ensure_gdal_registered();
  const auto vrt = dir / "big.vrt";
  {
    GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("VRT");
    GDALDataset* big = driver->Create(vrt.c_str(), 1000000, 1000000, 1, GDT_Float32, nullptr);
    ASSERT_NE(big, nullptr);
    double gt[6] = {100000, 1, 0, 7000000, 0, -1};
    big->SetGeoTransform(gt);
    big->SetProjection(test::metric_crs_wkt().c_str());
    GDALClose(big);
  }
  const auto out = dir / "c.tif";
  const auto start = std::chrono::steady_clock::now();
  expect_refused(test::run_umbra("sem " + vrt.string() + " --all -o " + out.string()),
                 "of working memory (a DSM window of 1000000000000 cells, the whole DSM, since "
                 "--max-distance is unlimited)");
  // Bounded rays fit in memory; the 360-band cube of 10^12 cells does not fit any disk.
  expect_refused(
      test::run_umbra("sem " + vrt.string() + " --all --max-distance 100 -o " + out.string()),
      "uncompressed");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(30))
      << "refused up front, not after reading";
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_TRUE(temporaries_in(dir.path()).empty());
  expect_refused(test::run_umbra("sem " + kDsm + " --all --memory 16M -o " + out.string()),
                 "over the budget of 16.0 MiB (--memory)");
}

// ---- A6, A7: numbers

TEST(Hardening, AbsurdAndNonFiniteNumbersAreRefusedNamingTheFlag) {
  const std::string sem = "sem " + kDsm + " --point " + kPoint;
  const std::pair<std::string, std::string> cases[] = {
      {sem + " --azimuth-step 1e-9", "--azimuth-step: '1e-9' is outside 0.01 .. 360 deg"},
      {sem + " --observer-height nan", "--observer-height: 'nan' is not a finite number"},
      {"sem " + kDsm + " --all --open-sky o.tif --cutoff nan", "--cutoff: 'nan'"},
      {"sem " + kDsm + " --all --tile 3", "--tile 3 is outside 16 .. 8192"},
      {"simulate " + kDsm + " --rate inf", "--rate: 'inf' is not a finite number"},
      {"sampling study --height -4", "--height: '-4' is outside"},
  };
  for (const auto& [args, needle] : cases) expect_refused(test::run_umbra(args), needle);
  // Beyond the diagonal is the DSM edge: the same masks, with a note instead of an overflow.
  const auto far = test::run_umbra(sem + " --max-distance 1e300");
  const auto edge = test::run_umbra(sem);
  ASSERT_EQ(far.exit_code, 0) << far.err;
  EXPECT_EQ(far.out, edge.out);
  EXPECT_NE(far.err.find("beyond the DSM's diagonal"), std::string::npos) << far.err;
}

TEST(Hardening, InfiniteDsmCellsAreNodataWithAWarning) {
  test::TempDir dir;
  raster::Raster<float> dsm = test::flat_dsm(60, 60, 10.0f);
  for (int r = 0; r < 60; ++r) dsm.at(r, 40) = 30.0f;  // a wall east of the point
  raster::Raster<float> with_nodata = dsm;
  dsm.at(10, 20) = std::numeric_limits<float>::infinity();
  dsm.at(50, 20) = -std::numeric_limits<float>::infinity();
  with_nodata.at(10, 20) = -9999.0f;
  with_nodata.at(50, 20) = -9999.0f;
  const double gt[6] = {1000, 1, 0, 2000, 0, -1};
  test::write_test_geotiff(dir / "inf.tif", dsm, gt, test::metric_crs_wkt(), -9999.0);
  test::write_test_geotiff(dir / "nd.tif", with_nodata, gt, test::metric_crs_wkt(), -9999.0);
  const std::string at = " --point 1020.5,1969.5 --azimuth-step 10";
  const auto inf = test::run_umbra("sem " + (dir / "inf.tif").string() + at);
  const auto nd = test::run_umbra("sem " + (dir / "nd.tif").string() + at);
  ASSERT_EQ(inf.exit_code, 0) << inf.err;
  EXPECT_NE(inf.err.find("infinite values in band 1"), std::string::npos) << inf.err;
  // Row by row the same masks apart from the file name (nothing at 90 degrees north).
  EXPECT_EQ(inf.out, nd.out);
  const auto bulk = test::run_umbra("sem " + (dir / "inf.tif").string() + " --all --svf " +
                                    (dir / "svf.tif").string());
  ASSERT_EQ(bulk.exit_code, 0) << bulk.err;
  EXPECT_NE(bulk.err.find("2 infinite values in band 1 are treated as nodata"), std::string::npos)
      << bulk.err;
}

TEST(Hardening, AnOverflowingConfigNumberNamesTheFile) {
  test::TempDir dir;
  std::ofstream(dir / "model.json") << "{\"los_cn0_intercept_dbhz\": 1e999}";
  expect_refused(test::run_umbra("simulate " + kDsm + " --config " + (dir / "model.json").string() +
                                 " --print-config"),
                 (dir / "model.json").string() + ": [json.exception.out_of_range.406]");
}

// ---- A8: signals

pid_t spawn_umbra(const std::vector<std::string>& args, const std::filesystem::path& log) {
  std::vector<std::string> all{test::umbra_binary().string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  posix_spawn(&pid, argv[0], &files, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  return pid;
}

TEST(Hardening, SigintAndSigtermRemoveTheTemporaryFiles) {
  test::TempDir dir;
  test::write_test_geotiff(dir / "city.tif", test::flat_dsm(1500, 1500, 5.0f));
  for (int sig : {SIGINT, SIGTERM}) {
    const auto cube = dir / "cube.tif";
    const pid_t pid = spawn_umbra({"sem", (dir / "city.tif").string(), "--all", "-o", cube.string(),
                                   "--svf", (dir / "svf.tif").string()},
                                  dir / "log.txt");
    ASSERT_GT(pid, 0);
    // Wait until the outputs' temporary files exist, then interrupt.
    bool started = false;
    for (int i = 0; i < 600 && !started; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      started = temporaries_in(dir.path()).size() >= 2;
    }
    ASSERT_TRUE(started) << slurp(dir / "log.txt");
    kill(pid, sig);
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == sig) << status;
    EXPECT_TRUE(temporaries_in(dir.path()).empty());
    EXPECT_FALSE(std::filesystem::exists(cube));
  }
  // A temporary file of a dead process is listed, never deleted.
  const auto stale = dir / ".old.999999999-0.tmp.tif";
  std::ofstream(stale) << "x";
  const auto r =
      test::run_umbra("sem " + kDsm + " --point " + kPoint + " -o " + (dir / "m.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("temporary files of interrupted umbra runs (not removed): "
                       ".old.999999999-0.tmp.tif"),
            std::string::npos)
      << r.err;
  EXPECT_TRUE(std::filesystem::exists(stale));
}

// ---- A9, A10: the observation table

TEST(Hardening, ATableInAMapCrsReadsBackAsTheSameEcefReceivers) {
  test::TempDir dir;
  const std::string obs = "-q obs " + kGeonetObs + " --nav " + kGeonetNav + " -o ";
  ASSERT_EQ(test::run_umbra(obs + (dir / "ecef.csv").string()).exit_code, 0);
  ASSERT_EQ(test::run_umbra(obs + (dir / "map.csv").string() + " --crs EPSG:6677").exit_code, 0);
  const auto ecef = gnss::read_observations(dir / "ecef.csv");
  const auto map = gnss::read_observations(dir / "map.csv");
  ASSERT_EQ(ecef.size(), map.size());
  for (std::size_t i = 0; i < ecef.size(); ++i) {
    EXPECT_LT((ecef[i].receiver - map[i].receiver).norm(), 2e-3) << i;  // mm rounding of both
    EXPECT_EQ(ecef[i].sat, map[i].sat);
  }
  // The reader without a CRS conversion refuses instead of taking metres in Japan as ECEF.
  EXPECT_THROW(gnss::read_observation_table(dir / "map.csv"), Error);
  // A map-frame table under ECEF column names (as `obs --crs` wrote it before): refused.
  std::string text = slurp(dir / "map.csv");
  text = text.substr(text.find('\n') + 1);
  text.replace(text.find("rx_e,rx_n,rx_h"), 14, "rx_x,rx_y,rx_z");
  std::ofstream(dir / "old.csv") << text;
  expect_refused(test::run_umbra("visibility " + kDsm + " " + (dir / "old.csv").string()),
                 "old.csv:2: rx_x,rx_y,rx_z (-19996, -93071, 70) are not ECEF metres");
  expect_refused(test::run_umbra(obs + (dir / "t.bin").string() + " --crs EPSG:6677"),
                 "the binary table keeps receivers in ECEF");
}

TEST(Hardening, ARinexFileWithoutCn0KeepsItsReceivedSatellites) {
  test::TempDir dir;
  const std::string obs = "obs " + kGeonetObs + " --nav " + kGeonetNav + " -o ";
  const auto r = test::run_umbra(obs + (dir / "t.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("no C/N0 recorded for GPS"), std::string::npos) << r.err;
  ASSERT_EQ(test::run_umbra("-q " + obs + (dir / "t.bin").string()).exit_code, 0);
  for (const auto* name : {"t.csv", "t.bin"}) {
    const auto rows = gnss::read_observation_table(dir / name);
    std::size_t received = 0, with_cn0 = 0;
    for (const auto& o : rows) {
      received += o.received;
      with_cn0 += o.has_cn0();
    }
    // RTKLIB's SPP of this file uses 7-9 satellites in each of its 120 epochs: 948 signals
    // (`umbra obs --summary`'s count of L1 C/A rows); none has a C/N0.
    EXPECT_EQ(received, 948u) << name;
    EXPECT_EQ(with_cn0, 0u) << name;
    EXPECT_EQ(rows.size(), 948u + 90u) << name;
  }
}

// ---- A11: the smaller ones

TEST(Hardening, ThreadsOneIsReportedAsOneThread) {
  test::TempDir dir;
  const auto r = test::run_umbra("--threads 1 sem " + kDsm +
                                 " --all --max-distance 5 --azimuth-step 90 --svf " +
                                 (dir / "svf.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("backend CPU, 1 thread (TBB)"), std::string::npos) << r.err;
}

TEST(Hardening, ByteOrderMarksAreAcceptedOnCsvInputs) {
  test::TempDir dir;
  std::ofstream(dir / "bom.csv") << "\xEF\xBB\xBFid,x,y\na,147830,6398690\n";
  std::ofstream(dir / "plain.csv") << "id,x,y\na,147830,6398690\n";
  const auto bom = test::run_umbra("sem " + kDsm + " --points " + (dir / "bom.csv").string());
  const auto plain = test::run_umbra("sem " + kDsm + " --points " + (dir / "plain.csv").string());
  ASSERT_EQ(bom.exit_code, 0) << bom.err;
  EXPECT_EQ(bom.out, plain.out);
}

TEST(Hardening, AMaskLayerThatMissesTheDsmIsRefused) {
  test::TempDir dir;
  std::ofstream(dir / "far.geojson")
      << R"({"type":"FeatureCollection","features":[{"type":"Feature","properties":{},)"
      << R"("geometry":{"type":"Polygon","coordinates":[[[0,0],[10,0],[10,10],[0,10],[0,0]]]}}]})";
  const auto out = dir / "svf.tif";
  expect_refused(test::run_umbra("sem " + kDsm + " --mask " + (dir / "far.geojson").string() +
                                 " --svf " + out.string()),
                 "far.geojson: 0 target cells: its features (extent");
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(Hardening, GnssLoggerRowsWithExtraFieldsAreSkippedAndCounted) {
  test::TempDir dir;
  const auto demo =
      test::data_dir() / "gnss/android/gnsslogger_demo/pseudoranges_log_2016_06_30_21_26_07.txt";
  std::ifstream in(demo);
  std::ofstream out(dir / "log.txt");
  std::string line;
  int raw = 0, damaged_line = 0, n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind("Raw,", 0) == 0 && ++raw == 40) {
      line.insert(line.find(',', 20), ",7");  // a stray field shifts everything after it
      damaged_line = n;
    }
    out << line << "\n";
  }
  out.close();
  const auto nav = test::data_dir() / "gnss/android/gnsslogger_demo/hour1820.16n";
  const auto r = test::run_umbra("-q obs " + (dir / "log.txt").string() + " --nav " + nav.string() +
                                 " --summary");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(fmt::format("1 rows skipped as damaged (extra or missing fields), the "
                                   "first at line {}",
                                   damaged_line)),
            std::string::npos)
      << r.out;
}

TEST(Hardening, AnEndlessLineIsRefusedInsteadOfBuffered) {
  expect_refused(test::run_umbra("obs /dev/zero --nav " + kGeonetNav),
                 "/dev/zero:1: a line longer than 1048576 bytes");
}

TEST(Hardening, ControlCharactersFromInputsAreEscapedInMessages) {
  test::TempDir dir;
  std::ofstream(dir / "p.csv") << "id,x,y\n\x1b[2J\x1b]0;owned\x07,1,2\n";
  const auto r = test::run_umbra("sem " + kDsm + " --points " + (dir / "p.csv").string());
  expect_refused(r, "point \\x1b[2J\\x1b]0;owned\\x07 (1, 2) lies outside the DSM");
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  EXPECT_EQ(printable("a\xc2\x9b"
                      "b"),
            "a\\xc2\\x9bb");  // C1 CSI in UTF-8
}

TEST(Hardening, InfoWritesNothingBesideItsInputsAndNamesGeographicUnits) {
  test::TempDir dir;
  std::filesystem::copy_file(kDsm, dir / "g.tif");
  raster::ensure_gdal_registered();
  {
    GDALDataset* src = static_cast<GDALDataset*>(GDALOpen((dir / "g.tif").c_str(), GA_ReadOnly));
    GDALDataset* vrt = GetGDALDriverManager()->GetDriverByName("VRT")->CreateCopy(
        (dir / "t.vrt").c_str(), src, FALSE, nullptr, nullptr, nullptr);
    GDALClose(vrt);
    GDALClose(src);
  }
  const auto before = std::distance(std::filesystem::directory_iterator(dir.path()),
                                    std::filesystem::directory_iterator());
  ASSERT_EQ(test::run_umbra("info " + (dir / "t.vrt").string()).exit_code, 0);
  ASSERT_EQ(test::run_umbra("info --json " + (dir / "g.tif").string()).exit_code, 0);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()),
                          std::filesystem::directory_iterator()),
            before);
  EXPECT_FALSE(std::filesystem::exists(dir / "g.tif.aux.xml"));

  raster::Raster<float> r = test::flat_dsm(10, 10, 1.0f);
  const double gt[6] = {11.9, 0.001, 0, 57.7, 0, -0.001};
  test::write_test_geotiff(dir / "geo.tif", r, gt, test::wgs84_wkt());
  const auto text = test::run_umbra("info " + (dir / "geo.tif").string());
  EXPECT_NE(text.out.find("cell size:  0.001 x 0.001 deg"), std::string::npos) << text.out;
  const auto json =
      nlohmann::json::parse(test::run_umbra("info --json " + (dir / "geo.tif").string()).out);
  EXPECT_EQ(json["cell_size_unit"], "deg");
  const auto metric = nlohmann::json::parse(test::run_umbra("info --json " + kDsm).out);
  EXPECT_EQ(metric["cell_size_unit"], "m");
}

// Google's own SvAzimuth/SvElevation at the WLS position are a third-party oracle for the rows.
TEST(Hardening, AGsdcDeviceGnssTableIsReadWithItsWlsReceiver) {
  test::TempDir dir;
  const auto device = test::data_dir() / "gnss/android/gsdc2022_mtv/device_gnss.csv";
  const auto nav = test::data_dir() / "gnss/android/brdc1190.21n";
  const auto r = test::run_umbra("-q obs " + device.string() + " --nav " + nav.string() +
                                 " --receiver wls -o " + (dir / "t.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = gnss::read_observation_table(dir / "t.csv");
  // Google's values per (utcTimeMillis, GPS svid) for L1 rows.
  std::ifstream in(device);
  std::string line;
  std::getline(in, line);
  const auto header = csv::split_line(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  struct Google {
    double az, el;
    gnss::Vec3 wls;
  };
  std::map<std::pair<std::int64_t, int>, Google> google;
  while (std::getline(in, line)) {
    const auto f = csv::split_line(line);
    if (f[col["ConstellationType"]] != "1" || f[col["SignalType"]] != "GPS_L1") continue;
    google[{std::stoll(f[col["utcTimeMillis"]]), std::stoi(f[col["Svid"]])}] = {
        std::stod(f[col["SvAzimuthDegrees"]]),
        std::stod(f[col["SvElevationDegrees"]]),
        {std::stod(f[col["WlsPositionXEcefMeters"]]), std::stod(f[col["WlsPositionYEcefMeters"]]),
         std::stod(f[col["WlsPositionZEcefMeters"]])}};
  }
  ASSERT_GE(google.size(), 40u);
  std::size_t compared = 0;
  for (const auto& o : rows) {
    if (!o.received) continue;
    // GPS time back to the UTC milliseconds of the file (18 leap seconds in 2021).
    const auto ms = static_cast<std::int64_t>(std::llround((o.time + 315964800.0 - 18.0) * 1e3));
    const auto it = google.find({ms, o.sat.prn});
    if (it == google.end()) continue;
    ++compared;
    EXPECT_NEAR(o.el_deg, it->second.el, 0.02) << o.sat.str();
    EXPECT_NEAR(std::remainder(o.az_deg - it->second.az, 360.0), 0.0, 0.05) << o.sat.str();
    EXPECT_LT((o.receiver - it->second.wls).norm(), 2e-3);
  }
  EXPECT_GE(compared, 40u);
  expect_refused(test::run_umbra("obs " + kGeonetObs + " --nav " + kGeonetNav + " --receiver wls"),
                 "is not a GSDC device_gnss.csv");
}

}  // namespace
}  // namespace umbra

// Android GnssLogger logs of several versions: record counts, GPS time against Google's
// derived files, chipset Status az/el against the satellites' positions.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "gnss/geodesy.hpp"
#include "gnss/gnsslogger.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using namespace gnss;

std::filesystem::path android(const std::string& relative) {
  return test::data_dir() / "gnss/android" / relative;
}

// Counts by line prefix (grep -c '^Raw,' etc.), minus rows the reader must skip.
TEST(GnssLogger, EveryVersionParsesWithItsRecordCounts) {
  const auto v14 =
      read_gnsslogger(android("gnsslogger_demo/pseudoranges_log_2016_06_30_21_26_07.txt"));
  EXPECT_EQ(v14.version.rfind("1.4.0.0", 0), 0u) << v14.version;
  EXPECT_EQ(v14.raw.size(), 1379u);  // v1.4's " Svid" column found despite its leading space
  EXPECT_EQ(v14.fixes.size(), 216u);
  EXPECT_EQ(v14.raw[0].svid, v14.raw[0].sat->prn);
  const auto v2001 = read_gnsslogger(
      android("ucl_london/gnss_log_2020_02_11_08_49_29_samsung_s10_first400lines.txt"));
  EXPECT_EQ(v2001.version.rfind("v2.0.0.1", 0), 0u);
  EXPECT_EQ(v2001.raw.size() + static_cast<std::size_t>(v2001.raw_without_gps_time), 378u);
  EXPECT_EQ(v2001.fixes.size(), 11u);
  std::set<System> systems;
  for (const auto& r : v2001.raw)
    if (r.sat) systems.insert(r.sat->system);
  EXPECT_GE(systems.size(), 4u);  // GPS, GLONASS, Galileo, BeiDou (and QZSS) in London
  const auto v2042 = read_gnsslogger(android("gsdc2021_pixel4/Pixel4_GnssLog.txt"));
  EXPECT_EQ(v2042.raw.size(), 29u);
  EXPECT_EQ(v2042.status.size(), 14u);
  EXPECT_EQ(v2042.fixes.size(), 4u);  // of 5: one has the garbled altitude "-29co.199999"
  EXPECT_EQ(v2042.unreadable_rows, 1);
  const auto v3 = read_gnsslogger(android("pixel7_stanford/gnss_log_pixel7.txt"));
  EXPECT_EQ(v3.raw.size(), 930u);
  EXPECT_EQ(v3.fixes.size(), 243u);
  const auto gsdc = read_gnsslogger(android("gsdc2023_pixel7pro/gnss_log.txt"));
  EXPECT_EQ(gsdc.raw.size(), 180u);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream s(line);
  std::string x;
  while (std::getline(s, x, ',')) f.push_back(x);
  return f;
}

TEST(GnssLogger, GpsTimeMatchesTheDecimeterChallengeArrivalTimes) {
  const auto log = read_gnsslogger(android("gsdc2023_pixel7pro/gnss_log.txt"));
  std::ifstream in(android("gsdc2023_pixel7pro/device_gnss.csv"));
  std::string line;
  std::getline(in, line);
  const auto header = split(line);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t arrival = col("ArrivalTimeNanosSinceGpsEpoch"), time_nanos = col("TimeNanos");
  std::map<std::int64_t, double> arrival_by_time_nanos;
  while (std::getline(in, line)) {
    const auto f = split(line);
    if (f.size() <= arrival || f[arrival].empty()) continue;
    arrival_by_time_nanos[std::stoll(f[time_nanos])] = std::stod(f[arrival]);
  }
  ASSERT_FALSE(arrival_by_time_nanos.empty());
  int compared = 0;
  for (const auto& r : log.raw) {
    auto it = arrival_by_time_nanos.find(r.time_nanos);
    if (it == arrival_by_time_nanos.end()) continue;
    // The CSV prints 15 significant digits (1e4 ns at 1.4e18 ns); 64-bit integers keep every ns.
    EXPECT_NEAR(static_cast<double>(r.gps_time_ns()), it->second, 1e4);
    EXPECT_NEAR(r.gps_time(), it->second * 1e-9, 2e-5);
    ++compared;
  }
  EXPECT_EQ(compared, 180);
}

TEST(GnssLogger, GpsTimeMatchesTheGroundTruthEpochs) {
  const auto log = read_gnsslogger(android("gsdc2021_pixel4/Pixel4_GnssLog.txt"));
  std::ifstream in(android("gsdc2021_pixel4/Pixel4_ground_truth.csv"));
  std::string line;
  std::getline(in, line);
  std::set<std::int64_t> epochs_ms;
  while (std::getline(in, line)) epochs_ms.insert(std::stoll(split(line)[2]));
  int matched = 0;
  for (const auto& r : log.raw) {
    // millisSinceGpsEpoch of the 2021 challenge is TimeNanos - FullBiasNanos in whole ms.
    const std::int64_t ms = (r.time_nanos - r.full_bias_nanos) / 1000000;
    if (ms < *epochs_ms.begin() || ms > *epochs_ms.rbegin()) continue;
    EXPECT_TRUE(epochs_ms.count(ms)) << ms;
    ++matched;
  }
  EXPECT_GT(matched, 0);
}

// The chipset's Status az/el (whole degrees) against the direction of Google's derived
// satellite positions (extrapolated with their velocities) from the ground-truth position.
TEST(GnssLogger, StatusAzElWithinTwoAndAHalfDegreesOfComputed) {
  const auto log = read_gnsslogger(android("gsdc2021_pixel4/Pixel4_GnssLog.txt"));
  std::ifstream derived(android("gsdc2021_pixel4/Pixel4_derived.csv"));
  std::string line;
  std::getline(derived, line);
  struct State {
    double t_ms;
    Vec3 p, v;
  };
  std::map<std::pair<int, int>, State> last;  // (constellation, svid) -> latest derived state
  while (std::getline(derived, line)) {
    const auto f = split(line);
    last[{std::stoi(f[3]), std::stoi(f[4])}] = {
        std::stod(f[2]), Vec3(std::stod(f[7]), std::stod(f[8]), std::stod(f[9])),
        Vec3(std::stod(f[10]), std::stod(f[11]), std::stod(f[12]))};
  }
  std::ifstream truth(android("gsdc2021_pixel4/Pixel4_ground_truth.csv"));
  std::getline(truth, line);
  std::getline(truth, line);
  const auto g = split(line);
  const Vec3 rx = ecef_from_geodetic({std::stod(g[3]), std::stod(g[4]), std::stod(g[5])});
  int compared = 0;
  for (const auto& s : log.status) {
    ASSERT_TRUE(s.sat.has_value());
    const int constellation = s.sat->system == System::galileo   ? 6
                              : s.sat->system == System::gps     ? 1
                              : s.sat->system == System::glonass ? 3
                              : s.sat->system == System::beidou  ? 5
                                                                 : 4;
    const int svid = s.sat->system == System::qzss ? s.sat->prn + 192 : s.sat->prn;
    auto it = last.find({constellation, svid});
    if (it == last.end() || s.el_deg <= 0) continue;
    const double gps_ms = static_cast<double>(s.unix_ms) - 315964800000.0 + 18000.0;
    const double dt = (gps_ms - it->second.t_ms) * 1e-3;
    const AzEl ae = azimuth_elevation(rx, it->second.p + it->second.v * dt);
    double daz = std::fabs(ae.az_deg - s.az_deg);
    daz = std::min(daz, 360.0 - daz);
    EXPECT_LE(daz * std::cos(ae.el_deg * M_PI / 180.0), 2.5) << s.sat->str();
    EXPECT_LE(std::fabs(ae.el_deg - s.el_deg), 2.5) << s.sat->str();
    ++compared;
  }
  EXPECT_GE(compared, 8);
}

void expect_log_error(const std::string& content, const std::string& needle) {
  test::TempDir dir;
  const auto path = dir / "log.txt";
  std::ofstream(path) << content;
  try {
    read_gnsslogger(path);
    ADD_FAILURE() << "no error for " << needle;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("log.txt"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(GnssLogger, BadInputNamesFileAndLine) {
  expect_log_error("", "not a GnssLogger log");
  expect_log_error("# Version: v9.9\nRaw,1,2,3\n",
                   "log.txt:2: a Raw row before its '# Raw,...' header");
  std::ifstream in(android("gsdc2023_pixel7pro/gnss_log.txt"));
  std::string text, line;
  int n = 0, raw_line = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind("Raw,", 0) == 0 && raw_line == 0) {
      raw_line = n;
      line = line.substr(0, 60);  // truncated
    }
    text += line + "\n";
  }
  expect_log_error(text, "log.txt:" + std::to_string(raw_line) + ": a Raw row of");
  // The same cut on the last line is how a log ends when the app is stopped: skipped.
  test::TempDir dir;
  const auto full = android("gsdc2023_pixel7pro/gnss_log.txt");
  std::ifstream again(full);
  std::string body;
  int lines = 0;
  while (std::getline(again, line)) body += line + "\n", ++lines;
  body.resize(body.size() - 40);
  std::ofstream(dir / "cut.txt") << body;
  const auto cut = read_gnsslogger(dir / "cut.txt");
  EXPECT_EQ(cut.truncated_last_line, lines);
  EXPECT_EQ(cut.raw.size(), 179u);
}

}  // namespace
}  // namespace umbra

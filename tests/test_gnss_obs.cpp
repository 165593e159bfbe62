// RINEX observation files and the observation table.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include "core/error.hpp"
#include "gnss/epoch_emitter.hpp"
#include "gnss/observations.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/rinex_obs.hpp"
#include "gnss/smartloc.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using namespace gnss;

std::filesystem::path gnss_data(const std::string& relative) {
  return test::data_dir() / "gnss" / relative;
}

struct Counts {
  int epochs = 0;
  std::size_t sat_observations = 0;
  ObsEpoch first;
};

Counts count(const std::filesystem::path& path) {
  RinexObsReader reader(path);
  Counts c;
  ObsEpoch e;
  while (reader.next(e)) {
    if (c.epochs == 0) c.first = e;
    ++c.epochs;
    c.sat_observations += e.sats.size();
  }
  return c;
}

TEST(RinexObs, Rinex211MixedUbloxInBerlin) {
  const auto path = gnss_data("smartloc_berlin/Berlin_Potsdamer_Platz.obs");
  RinexObsReader reader(path);
  EXPECT_DOUBLE_EQ(reader.header().version, 2.11);
  EXPECT_EQ(reader.cn0_type(System::gps), "S1");
  EXPECT_FALSE(reader.header().approx_position.has_value());  // the file's header has none
  const Counts c = count(path);
  EXPECT_EQ(c.epochs, 1375);  // 5 Hz over 283.4 s (RTKLIB's oracle note: 1375 epochs)
  // First epoch (line 13): 19 satellites, G12 first with C1 19834589.652 and S1 49.
  ASSERT_EQ(c.first.sats.size(), 19u);
  EXPECT_EQ(c.first.sats[0].sat.str(), "G12");
  EXPECT_DOUBLE_EQ(c.first.sats[0].values[0], 19834589.652);
  EXPECT_DOUBLE_EQ(c.first.sats[0].values[reader.type_index(System::gps, "S1")], 49.0);
  EXPECT_EQ(c.first.sats[18].sat.str(), "S20");
  EXPECT_EQ(c.first.sats[0].ssi[0], 8);  // "19834589.652 8": no LLI, signal strength 8
  EXPECT_EQ(c.first.sats[0].lli[0], 0);
  EXPECT_EQ(c.first.time, gps_from_calendar({2016, 6, 6, 11, 10, 41.7}));
}

TEST(RinexObs, Rinex210GeonetWithHeaderPosition) {
  const auto path = gnss_data("rtklib_testdata/07590920.05o");
  RinexObsReader reader(path);
  ASSERT_TRUE(reader.header().approx_position.has_value());
  EXPECT_NEAR(reader.header().approx_position->x(), -3976219.5082, 1e-6);
  EXPECT_EQ(reader.header().interval_s, 30.0);
  EXPECT_EQ(reader.cn0_type(System::gps), "");  // L1 C1 L2 P2: no signal strength
  const Counts c = count(path);
  EXPECT_EQ(c.epochs, 120);
  ASSERT_EQ(c.first.sats.size(), 8u);
  EXPECT_EQ(c.first.sats[0].sat.str(), "G03");
  EXPECT_DOUBLE_EQ(c.first.sats[0].values[0], 55923622.160);
  EXPECT_EQ(c.first.sats[0].lli[0], 0);
  EXPECT_EQ(c.first.sats[0].lli[2], 4);  // L2 "43647388.2424": LLI 4, anti-spoofing on
  EXPECT_EQ(c.first.sats[0].ssi[2], 0);
}

TEST(RinexObs, SecondGeonetStation) {
  const auto path = gnss_data("rtklib_testdata/30400920.05o");
  RinexObsReader reader(path);
  ASSERT_TRUE(reader.header().approx_position.has_value());
  EXPECT_NEAR(reader.header().approx_position->z(), 3649902.7667, 1e-6);
  EXPECT_EQ(count(path).epochs, 120);
}

TEST(RinexObs, Rinex303AndroidWithS1cAndS5q) {
  const auto path = gnss_data("gnss_lib_py/gnss_log_pixel7.23o");
  RinexObsReader reader(path);
  EXPECT_EQ(reader.cn0_type(System::gps), "S1C");
  EXPECT_EQ(reader.cn0_type(System::glonass), "S1C");
  EXPECT_EQ(reader.type_index(System::galileo, "S5Q"), 7);
  const Counts c = count(path);
  EXPECT_EQ(c.epochs, 48);
  ASSERT_EQ(c.first.sats.size(), 19u);
  EXPECT_EQ(c.first.sats[0].sat.str(), "G04");
  EXPECT_DOUBLE_EQ(c.first.sats[0].values[3], 29.972);
  EXPECT_TRUE(std::isnan(c.first.sats[0].values[7]));         // G04 has no L5 signal
  EXPECT_DOUBLE_EQ(c.first.sats[3].values[4], 21968977.793);  // G08 C5Q
  EXPECT_DOUBLE_EQ(c.first.sats[3].values[7], 31.831);        // G08 S5Q
}

void expect_obs_error(const std::string& name, const std::string& content,
                      const std::string& needle) {
  test::TempDir dir;
  const auto path = dir / name;
  std::ofstream(path) << content;
  try {
    count(path);
    ADD_FAILURE() << "no error for " << needle;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

using test::head_of;

TEST(RinexObs, BadInputNamesFileAndLine) {
  const auto berlin = gnss_data("smartloc_berlin/Berlin_Potsdamer_Platz.obs");
  expect_obs_error("empty.obs", "", "no END OF HEADER");
  expect_obs_error("cut.obs", head_of(berlin, 12 + 2 + 7), "truncated");  // 7 of 19 satellites
  std::string v4 = head_of(berlin, 40);
  v4.replace(0, 9, "     4.01");
  expect_obs_error("v4.obs", v4, "RINEX version 4.01 is not supported");
  expect_obs_error(
      "x.crx", "1.0                 COMPACT RINEX FORMAT                    CRINEX VERS   / TYPE\n",
      "crx2rnx");
  expect_obs_error("x.obs.gz", "\x1f\x8b", "decompress");
  std::string garbled = head_of(berlin, 20);
  garbled.replace(garbled.find("19834589.652"), 12, "1983x589.652");
  expect_obs_error("garbled.obs", garbled, "garbled.obs:15:");
}

BroadcastOrbits berlin_gps_orbits() {
  BroadcastOrbits orbits;
  orbits.add(read_rinex_nav(gnss_data("smartloc_berlin/brdc1580.16n")));
  orbits.finish();
  return orbits;
}

TEST(ObservationTable, ReceivedRowsCarryCn0AndMissingRowsAreTheUnreceivedSatellitesAboveTheCutoff) {
  const BroadcastOrbits orbits = berlin_gps_orbits();
  ObservationOptions options;
  options.cutoff_deg = 10.0;
  options.receiver = Vec3(3785108.1107158, 899901.49390314, 5037234.4571748);  // ground truth
  std::vector<Observation> rows;
  const auto stats =
      observations_from_rinex(gnss_data("smartloc_berlin/Berlin_Potsdamer_Platz.obs"), orbits,
                              options, [&](const Observation& o) { rows.push_back(o); });
  EXPECT_EQ(stats.epochs, 1375u);
  // Brute force per epoch: every GPS satellite of the orbits either has a row (received) or,
  // when above the cut-off, a missing row.
  std::map<GpsSeconds, std::set<SatId>> received, missing;
  for (const Observation& o : rows) {
    EXPECT_EQ(o.sat.system, System::gps);
    (o.missing() ? missing : received)[o.time].insert(o.sat);
    if (!o.missing()) {
      EXPECT_GE(o.cn0_dbhz, 10.0);
      EXPECT_LE(o.cn0_dbhz, 60.0);
    } else {
      EXPECT_GE(o.el_deg, 10.0);
    }
  }
  EXPECT_EQ(received.size(), 1375u);
  const GpsSeconds t = received.begin()->first;
  for (const SatId& sat : orbits.satellites()) {
    const auto p = position_seen_from(orbits, sat, t, *options.receiver);
    if (!p) continue;
    const double el = azimuth_elevation(*options.receiver, *p).el_deg;
    const bool got = received[t].count(sat) > 0, lost = missing[t].count(sat) > 0;
    EXPECT_FALSE(got && lost) << sat.str();
    EXPECT_EQ(lost, !got && el >= 10.0) << sat.str() << " el " << el;
  }
  // In this street canyon some satellites above 10 deg are always lost.
  EXPECT_GT(stats.missing.at(System::gps), 1000u);
  EXPECT_GT(stats.no_orbit, 0u);  // the SBAS and GLONASS signals, with GPS orbits only
}

}  // namespace
}  // namespace umbra

namespace umbra {
namespace {

TEST(ObservationTable, GnssLoggerLogTakesTheReceiverFromItsFixes) {
  const auto dir = test::data_dir() / "gnss/android/gnsslogger_demo";
  gnss::BroadcastOrbits orbits;
  orbits.add(gnss::read_rinex_nav(dir / "hour1820.16n"));
  orbits.finish();
  const auto log = dir / "pseudoranges_log_2016_06_30_21_26_07.txt";
  ASSERT_TRUE(gnss::is_gnsslogger_log(log));
  EXPECT_FALSE(gnss::is_gnsslogger_log(test::data_dir() / "gnss/rtklib_testdata/07590920.05o"));
  std::vector<gnss::Observation> rows;
  gnss::ObservationOptions options;
  const auto stats = gnss::observations_from_gnsslogger(
      log, orbits, options, [&](const gnss::Observation& o) { rows.push_back(o); });
  EXPECT_EQ(stats.epochs, 223u);  // distinct TimeNanos of the 1379 Raw rows
  EXPECT_EQ(stats.received.at(gnss::System::gps), 1379u);
  EXPECT_GT(stats.missing.at(gnss::System::gps), 0u);
  // Mountain View: every receiver position is a Fix near 37.42 N, 122.08 W.
  for (const auto& o : rows) {
    const gnss::Geodetic g = gnss::geodetic_from_ecef(o.receiver);
    ASSERT_NEAR(g.lat_deg, 37.4225, 0.01);
    ASSERT_NEAR(g.lon_deg, -122.0817, 0.01);
    if (o.missing()) {
      EXPECT_GE(o.el_deg, options.cutoff_deg);
    }
  }
}

}  // namespace
}  // namespace umbra

#include "gnss/trajectory.hpp"

namespace umbra {
namespace {

// The smartLoc ground truth (libRSF "point3 t X Y Z ...", t = 0 at TOW 126641.7) as the
// trajectory CSV umbra reads.
std::filesystem::path berlin_truth_csv(const test::TempDir& dir) {
  std::ifstream in(test::data_dir() / "gnss/smartloc_berlin/Berlin_Potsdamer_Platz_GT.txt");
  const auto path = dir / "truth.csv";
  std::ofstream out(path);
  out << "tow_s,x,y,z\n";
  std::string tag;
  double t, x, y, z;
  std::string rest;
  while (in >> tag >> t >> x >> y >> z && std::getline(in, rest))
    out << fmt::format("{:.3f},{:.4f},{:.4f},{:.4f}\n", 126641.7 + t, x, y, z);
  return path;
}

TEST(ObservationTable, TruthTrajectoryGivesEveryEpochItsPosition) {
  test::TempDir dir;
  const gnss::Trajectory truth = gnss::Trajectory::read_csv(berlin_truth_csv(dir));
  EXPECT_EQ(truth.size(), 1372u);
  // Interpolation: halfway between the first two points (t = 0 and 0.3 s).
  const gnss::GpsSeconds t0 = gnss::gps_from_week_tow(1900, 126641.7);
  const gnss::Vec3 a(3785108.1107158, 899901.49390314, 5037234.4571748);
  const gnss::Vec3 b(3785106.686634, 899901.7043552, 5037235.49532);
  EXPECT_LT((*truth.at(t0 + 0.15) - 0.5 * (a + b)).norm(), 0.01);
  EXPECT_FALSE(truth.at(t0 - 1.0).has_value());

  gnss::BroadcastOrbits orbits;
  orbits.add(gnss::read_rinex_nav(test::data_dir() / "gnss/smartloc_berlin/brdc1580.16n"));
  orbits.finish();
  gnss::ObservationOptions options;
  options.trajectory = &truth;
  std::map<gnss::GpsSeconds, gnss::Vec3> receiver_by_epoch;
  const auto stats = gnss::observations_from_rinex(
      test::data_dir() / "gnss/smartloc_berlin/Berlin_Potsdamer_Platz.obs", orbits, options,
      [&](const gnss::Observation& o) { receiver_by_epoch[o.time] = o.receiver; });
  // The recording runs 0.6 s past the last truth point: those epochs are skipped.
  EXPECT_EQ(stats.epochs + stats.epochs_without_position, 1375u);
  EXPECT_GT(stats.epochs, 1360u);
  EXPECT_LT((receiver_by_epoch.begin()->second - a).norm(), 0.01);
  // The car drives a loop of a few hundred metres and comes back near its start.
  double farthest = 0;
  for (const auto& [t, p] : receiver_by_epoch) farthest = std::max(farthest, (p - a).norm());
  EXPECT_GT(farthest, 100.0);
}

// Every reader asks the emitter for an epoch's receiver: the trajectory's, else --receiver, else
// the file's own, which is asked for only when neither option gives one.
TEST(EpochEmitter, TakesTheTrajectoryThenTheReceiverThenTheFilesOwnPosition) {
  struct NoOrbits : OrbitSource {
    std::optional<Vec3> position(const SatId&, GpsSeconds) const override { return {}; }
    std::vector<SatId> satellites() const override { return {}; }
  } orbits;
  test::TempDir dir;
  const Trajectory truth = Trajectory::read_csv(berlin_truth_csv(dir));
  const GpsSeconds t0 = gps_from_week_tow(1900, 126641.7);
  const Vec3 first_truth(3785108.1107158, 899901.49390314, 5037234.4571748);
  const Vec3 given(1.0, 2.0, 3.0), own(4.0, 5.0, 6.0);
  int asked = 0;
  const auto file_position = [&] {
    ++asked;
    return std::optional<Vec3>(own);
  };
  ObservationOptions options;
  ObservationStats stats;
  const std::function<void(const Observation&)> sink = [](const Observation&) {};
  EpochEmitter emitter(orbits, options, sink, stats);
  EXPECT_EQ(*emitter.receiver_at(t0, file_position), own);
  EXPECT_EQ(asked, 1);
  options.receiver = given;
  EXPECT_EQ(*emitter.receiver_at(t0, file_position), given);
  options.trajectory = &truth;
  EXPECT_LT((*emitter.receiver_at(t0, file_position) - first_truth).norm(), 0.01);
  // Before the trajectory starts: no receiver, whatever the options and the file say.
  EXPECT_FALSE(emitter.receiver_at(t0 - 1.0, file_position).has_value());
  EXPECT_EQ(asked, 1);
  // An epoch without a receiver is counted and emits nothing; one with a receiver counts.
  emitter.epoch(t0 - 1.0, std::nullopt, {});
  EXPECT_EQ(stats.epochs_without_position, 1u);
  EXPECT_EQ(stats.epochs, 0u);
  emitter.epoch(t0, given, {});
  EXPECT_EQ(stats.epochs, 1u);
  EXPECT_EQ(stats.epochs_without_position, 1u);
}

// Lines of the bundled smartLoc export (line 1 is its header).
std::string smartloc_lines(std::initializer_list<int> wanted) {
  std::ifstream in(gnss_data("smartloc_berlin/tu_chemnitz_berlin_1_raw.csv"));
  std::string line, out;
  for (int n = 1; std::getline(in, line); ++n)
    if (std::find(wanted.begin(), wanted.end(), n) != wanted.end()) out += line + "\n";
  return out;
}

TEST(SmartlocRaw, SignalsAtTheGroundTruthWithTheirNlosFlags) {
  test::TempDir dir;
  // G12 cno 50 NLOS 0, R02 cno 28 NLOS 1, G25 cno 29 NLOS '#', SBAS 120: all of the first epoch.
  std::ofstream(dir / "raw.csv") << smartloc_lines({1, 2, 4, 18, 20});
  ASSERT_TRUE(is_smartloc_raw(dir / "raw.csv"));
  EXPECT_FALSE(is_smartloc_raw(gnss_data("smartloc_berlin/Berlin_Potsdamer_Platz.obs")));
  BroadcastOrbits orbits;
  orbits.add(read_rinex_nav(gnss_data("smartloc_berlin/brdc1580.16n")));
  orbits.add(read_rinex_nav(gnss_data("smartloc_berlin/brdc1580.16g")));
  orbits.finish();
  ObservationOptions options;
  options.cutoff_deg = 90.0;  // received rows only
  std::vector<Observation> rows;
  NlosFlags flags;
  const ObservationStats stats = observations_from_smartloc(
      dir / "raw.csv", orbits, options, [&](const Observation& o) { rows.push_back(o); }, &flags);
  EXPECT_EQ(stats.epochs, 1u);
  ASSERT_EQ(rows.size(), 3u);  // SBAS left out
  std::map<std::string, Observation> by_sat;
  for (const Observation& o : rows) by_sat[o.sat.str()] = o;
  ASSERT_EQ(by_sat.count("G12") + by_sat.count("R02") + by_sat.count("G25"), 3u);
  EXPECT_DOUBLE_EQ(by_sat["G12"].cn0_dbhz, 50.0);
  EXPECT_DOUBLE_EQ(by_sat["R02"].cn0_dbhz, 28.0);
  const GpsSeconds t = gps_from_week_tow(1900, 126641.499999971);
  EXPECT_DOUBLE_EQ(by_sat["G12"].time, t);
  // GT lat 52.504560220676, lon 13.3736577411555, 76.0045786043629 m: gdaltransform EPSG:4979 ->
  // EPSG:4978 gives 3785109.03167287, 899901.361803773, 5037233.78520801.
  const Vec3 truth(3785109.03167287, 899901.361803773, 5037233.78520801);
  for (const Observation& o : rows) EXPECT_LT((o.receiver - truth).norm(), 1e-3);
  ASSERT_EQ(flags.size(), 2u);  // G25's '#' carries no flag
  EXPECT_FALSE(flags.at({t, SatId{System::gps, 12}}));
  EXPECT_TRUE(flags.at({t, SatId{System::glonass, 2}}));
}

TEST(SmartlocRaw, DamagedRowsNameTheFileAndLine) {
  test::TempDir dir;
  BroadcastOrbits orbits;
  orbits.add(read_rinex_nav(gnss_data("smartloc_berlin/brdc1580.16n")));
  orbits.finish();
  const auto expect_error = [&](const std::string& name, const std::string& text,
                                const std::string& expected) {
    std::ofstream(dir / name) << text;
    try {
      observations_from_smartloc(dir / name, orbits, {}, [](const Observation&) {});
      ADD_FAILURE() << name << " was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  const std::string header = smartloc_lines({1}), row = smartloc_lines({2});
  expect_error("cut.csv", header + row + row.substr(0, row.size() / 2), "cut.csv:3: ");
  std::string flag = row;
  flag.replace(flag.rfind(";0"), 2, ";maybe");
  expect_error("flag.csv", header + flag, "flag.csv:2: NLOS 'maybe'");
  std::string lat = row;
  lat.replace(lat.find("52.504560220676"), 15, "52.5O4560220676");
  expect_error("lat.csv", header + lat, "lat.csv:2: Latitude");
  expect_error("header.csv", "GPSWeek [weeks];GNSS identifier (gnssId) [];NLOS (0)\n" + row,
               "header.csv:1: no 'GPSSecondsOfWeek' column");
}

}  // namespace
}  // namespace umbra

// GNSS time, geodesy, RINEX navigation and SP3 parsing, broadcast orbits: against RTKLIB's
// az/el tables and against precise (SP3) orbits.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "gnss/geodesy.hpp"
#include "gnss/orbits.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/sp3.hpp"
#include "gnss/time.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using namespace gnss;

std::filesystem::path gnss_data(const std::string& relative) {
  return test::data_dir() / "gnss" / relative;
}

TEST(GnssTime, CalendarWeeksAndLeapSeconds) {
  EXPECT_EQ(gps_from_calendar({1980, 1, 6, 0, 0, 0.0}), 0.0);
  // SP3 headers give week and seconds of week of their first epoch.
  const GpsSeconds t = gps_from_calendar({2023, 3, 14, 0, 0, 0.0});
  EXPECT_EQ(gps_week(t), 2253);
  EXPECT_EQ(time_of_week(t), 172800.0);
  EXPECT_EQ(gps_week(gps_from_calendar({2016, 6, 6, 0, 0, 0.0})), 1900);
  const Calendar back = calendar_from_gps(gps_from_week_tow(2253, 172800.0 + 3723.5));
  EXPECT_EQ(back.year, 2023);
  EXPECT_EQ(back.day, 14);
  EXPECT_EQ(back.hour, 1);
  EXPECT_EQ(back.minute, 2);
  EXPECT_DOUBLE_EQ(back.second, 3.5);
  EXPECT_EQ(leap_seconds_at_utc({2016, 6, 6}), 17);
  EXPECT_EQ(leap_seconds_at_utc({2017, 1, 1}), 18);
  EXPECT_EQ(leap_seconds_at_utc({2005, 4, 2}), 13);
}

TEST(Geodesy, RoundTripAndAzimuthConvention) {
  const Geodetic berlin{52.5096, 13.3762, 80.0};
  const Geodetic back = geodetic_from_ecef(ecef_from_geodetic(berlin));
  EXPECT_NEAR(back.lat_deg, berlin.lat_deg, 1e-10);
  EXPECT_NEAR(back.lon_deg, berlin.lon_deg, 1e-10);
  EXPECT_NEAR(back.height_m, berlin.height_m, 1e-6);
  // A point 1 km north and 1 km up: azimuth 0, elevation 45; east: azimuth 90.
  const Vec3 rx = ecef_from_geodetic(berlin);
  const Eigen::Matrix3d enu = enu_rotation(berlin);
  const AzEl north = azimuth_elevation(rx, rx + enu.transpose() * Vec3(0, 1000, 1000));
  EXPECT_NEAR(std::fmod(north.az_deg + 180.0, 360.0) - 180.0, 0.0, 1e-9);
  EXPECT_NEAR(north.el_deg, 45.0, 1e-9);
  const AzEl east = azimuth_elevation(rx, rx + enu.transpose() * Vec3(1000, 0, 0));
  EXPECT_NEAR(east.az_deg, 90.0, 1e-9);
  EXPECT_NEAR(east.el_deg, 0.0, 1e-9);
}

// Record counts: every record of a file (records start on non-continuation lines; RINEX 2
// GPS records are 8 lines, GLONASS 4, so the counts are (lines - header) / 8 or / 4).
TEST(RinexNav, EverySampleFileParsesWithItsRecordCount) {
  EXPECT_EQ(read_rinex_nav(gnss_data("smartloc_berlin/brdc1580.16n")).kepler.size(), 418u);
  EXPECT_EQ(read_rinex_nav(gnss_data("smartloc_berlin/brdc1580.16g")).glonass.size(), 1169u);
  EXPECT_EQ(read_rinex_nav(gnss_data("rtklib_testdata/07590920.05n")).kepler.size(), 162u);
  EXPECT_EQ(read_rinex_nav(gnss_data("rtklib_testdata/brdc1820.10n")).kepler.size(), 421u);
  EXPECT_EQ(read_rinex_nav(gnss_data("multignss_orbits/brdc1180.21n")).kepler.size(), 105u);
  EXPECT_EQ(read_rinex_nav(gnss_data("rtklib_testdata/30400920.05n")).kepler.size(), 164u);
  EXPECT_EQ(read_rinex_nav(gnss_data("android/brdc1190.21n")).kepler.size(), 106u);
  // 3.05 mixed (GLONASS with 4 orbit lines): 4 C, 38 E, 4 G, 4 J, 6 R.
  const NavFile v305 =
      read_rinex_nav(gnss_data("multignss_orbits/BRDC00WRD_S_20230730000_01D_MN.rnx"));
  std::map<char, int> by_system;
  for (const auto& e : v305.kepler) ++by_system[static_cast<char>(e.sat.system)];
  EXPECT_EQ(by_system, (std::map<char, int>{{'C', 4}, {'E', 38}, {'G', 4}, {'J', 4}}));
  EXPECT_EQ(v305.glonass.size(), 6u);
  // 3.04 mixed: 6 records of each of G, R (7), E, C, J; SBAS and NavIC skipped and counted.
  const NavFile v304 =
      read_rinex_nav(gnss_data("multignss_orbits/BRDM00DLR_S_20230730000_01D_MN.rnx"));
  EXPECT_EQ(v304.kepler.size(), 24u);
  EXPECT_EQ(v304.glonass.size(), 7u);
  EXPECT_EQ(v304.skipped, (std::map<char, int>{{'I', 6}, {'S', 6}}));
}

// One line naming the file and line.
void expect_nav_error(const std::string& content, const std::string& needle) {
  test::TempDir dir;
  const auto path = dir / "bad.rnx";
  std::ofstream(path) << content;
  try {
    read_rinex_nav(path);
    ADD_FAILURE() << "no error for " << needle;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.rnx:"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

using test::head_of;

TEST(RinexNav, BadInputNamesFileAndLine) {
  const auto gps = gnss_data("smartloc_berlin/brdc1580.16n");
  expect_nav_error("", "no END OF HEADER");
  expect_nav_error(head_of(gps, 8 + 5), "truncated");  // a record cut after 5 of its 8 lines
  std::string v4 = head_of(gps, 8);
  v4.replace(0, 9, "     4.00");
  expect_nav_error(v4, "RINEX version 4 is not supported");
  const auto mixed = gnss_data("multignss_orbits/BRDC00WRD_S_20230730000_01D_MN.rnx");
  std::string unknown = head_of(mixed, 200);
  const std::size_t record = unknown.find("\nE01 ");
  unknown[record + 1] = 'X';
  expect_nav_error(unknown, "does not start a record");
  std::string garbled = head_of(gps, 16);
  garbled.replace(garbled.find("0.227009877562D-04"), 18, "0.2270098x7562D-04");
  expect_nav_error(garbled, ":9: '");
}

// Az/el of every row of an RTKLIB table (printed to 0.1 deg, so within 0.05 deg of the truth).
// Receiver positions are RTKLIB's own; satellites at the transmission time of each epoch.
void expect_matches_rtklib(const std::string& table, const std::string& nav_file,
                           std::size_t expected_rows) {
  BroadcastOrbits orbits;
  orbits.add(read_rinex_nav(gnss_data(nav_file)));
  orbits.finish();
  std::ifstream in(gnss_data("rtklib_oracles/" + table));
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line.rfind("gps_week,tow_s,sat,az_deg,el_deg", 0), 0u) << line;
  std::size_t rows = 0;
  double worst_az = 0, worst_el = 0;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string f[10];
    for (auto& x : f) std::getline(s, x, ',');
    const GpsSeconds t = gps_from_week_tow(std::stoi(f[0]), std::stod(f[1]));
    const SatId sat = *parse_sat_id(f[2]);
    const Vec3 rx(std::stod(f[7]), std::stod(f[8]), std::stod(f[9]));
    const auto p = position_seen_from(orbits, sat, t, rx);
    ASSERT_TRUE(p.has_value()) << line;
    const AzEl ae = azimuth_elevation(rx, *p);
    double daz = std::fabs(ae.az_deg - std::stod(f[3]));
    daz = std::min(daz, 360.0 - daz);
    // RTKLIB leaves out the Earth's rotation during the signal's flight from the direction (it
    // applies it to the range only); umbra rotates the emission point into the receiver's frame
    // of reception (~140 m at the satellite). That moves directions by < 0.001 deg on the sky,
    // which near the zenith is a larger azimuth change: compare azimuths as arcs on the sky.
    worst_az = std::max(worst_az, daz * std::cos(ae.el_deg * M_PI / 180.0));
    worst_el = std::max(worst_el, std::fabs(ae.el_deg - std::stod(f[4])));
    ++rows;
  }
  EXPECT_EQ(rows, expected_rows);
  // 0.05 deg of print rounding plus 1e-3 deg of float printing slack.
  EXPECT_LE(worst_az, 0.051) << table;
  EXPECT_LE(worst_el, 0.051) << table;
}

TEST(BroadcastOrbits, AzElMatchRtklibInBerlin) {
  expect_matches_rtklib("smartloc_bpp_gps_spp.azel.csv", "smartloc_berlin/brdc1580.16n", 4238);
}

TEST(BroadcastOrbits, AzElMatchRtklibAtGeonet0759) {
  expect_matches_rtklib("geonet0759_gps_spp.azel.csv", "rtklib_testdata/07590920.05n", 948);
}

struct Rms {
  double sum2 = 0;
  int n = 0;
  double value() const { return n ? std::sqrt(sum2 / n) : NAN; }
};

// Broadcast minus precise over every SP3 epoch (or a subsample), per system.
std::map<System, Rms> broadcast_vs_sp3(const std::vector<std::string>& navs,
                                       const std::string& sp3_file, std::size_t stride,
                                       std::map<std::string, int>* dropped = nullptr) {
  BroadcastOrbits orbits;
  for (const auto& n : navs) orbits.add(read_rinex_nav(gnss_data(n)));
  orbits.finish();
  if (dropped) *dropped = orbits.dropped();
  const Sp3 sp3 = Sp3::read(gnss_data(sp3_file));
  std::map<System, Rms> rms;
  for (const SatId& sat : sp3.satellites())
    for (std::size_t i = 0; i < sp3.epochs().size(); i += stride) {
      const auto precise = sp3.at_epoch(sat, i);
      const auto broadcast = orbits.position(sat, sp3.epochs()[i]);
      if (!precise || !broadcast) continue;
      Rms& r = rms[sat.system];
      r.sum2 += (*broadcast - *precise).squaredNorm();
      ++r.n;
    }
  for (const auto& [system, r] : rms)
    std::printf("%s vs %s: %s RMS %.2f m over %d positions\n", navs[0].c_str(), sp3_file.c_str(),
                std::string(system_name(system)).c_str(), r.value(), r.n);
  return rms;
}

TEST(BroadcastOrbits, GpsWithinThreeMetresOfIgsFinal2010) {
  const auto rms =
      broadcast_vs_sp3({"rtklib_testdata/brdc1820.10n"}, "rtklib_testdata/igs15904.sp3", 1);
  EXPECT_GT(rms.at(System::gps).n, 2000);
  EXPECT_LT(rms.at(System::gps).value(), 3.0);
}

TEST(BroadcastOrbits, GpsWithinThreeMetresOfCodeMgex2021) {
  const auto rms = broadcast_vs_sp3({"multignss_orbits/brdc1180.21n"},
                                    "multignss_orbits/COD0MGXFIN_20211180000_01D_05M_ORB.SP3", 1);
  EXPECT_GT(rms.at(System::gps).n, 500);
  EXPECT_LT(rms.at(System::gps).value(), 3.0);
}

TEST(BroadcastOrbits, EverySystemNearCodeRapid2023) {
  std::map<std::string, int> dropped;
  const auto rms =
      broadcast_vs_sp3({"multignss_orbits/BRDC00WRD_S_20230730000_01D_MN.rnx"},
                       "multignss_orbits/COD0OPSRAP_20230730000_01D_05M_ORB.SP3", 1, &dropped);
  for (const auto& [reason, count] : dropped)
    std::printf("dropped %d: %s\n", count, reason.c_str());
  ASSERT_TRUE(rms.count(System::gps));
  EXPECT_LT(rms.at(System::gps).value(), 3.0);
  for (const auto& [system, r] : rms) EXPECT_LT(r.value(), 10.0) << system_name(system);
}

// Epoch and satellite counts of every bundled SP3 file (grep -c '^\*' and the distinct P
// records), SP3-c and -d, 32 to 116 satellites, one file with a leading blank line.
TEST(Sp3, EverySampleFileParsesWithItsCounts) {
  const struct {
    const char* file;
    std::size_t epochs, satellites;
    char version;
  } files[] = {{"multignss_orbits/minimal.sp3d", 1, 116, 'd'},
               {"multignss_orbits/igs19362.sp3c", 96, 32, 'c'},
               {"multignss_orbits/grg21553.sp3", 55, 51, 'c'},
               {"multignss_orbits/COD0MGXFIN_20211180000_01D_05M_ORB.SP3", 73, 116, 'd'},
               {"multignss_orbits/COD0OPSRAP_20230730000_01D_05M_ORB.SP3", 3, 78, 'c'},
               {"rtklib_testdata/igs15904.sp3", 96, 32, 'c'}};
  for (const auto& f : files) {
    const Sp3 sp3 = Sp3::read(gnss_data(f.file));
    EXPECT_EQ(sp3.epochs().size(), f.epochs) << f.file;
    EXPECT_EQ(sp3.satellites().size(), f.satellites) << f.file;
    EXPECT_EQ(sp3.version(), f.version) << f.file;
  }
}

TEST(Sp3, InterpolationReproducesTheTableAndIsSmoothBetween) {
  const Sp3 sp3 = Sp3::read(gnss_data("rtklib_testdata/igs15904.sp3"));
  EXPECT_EQ(sp3.version(), 'c');
  EXPECT_EQ(sp3.epochs().size(), 96u);
  const SatId g05{System::gps, 5};
  const auto at = sp3.at_epoch(g05, 40);
  ASSERT_TRUE(at.has_value());
  EXPECT_LT((*sp3.position(g05, sp3.epochs()[40]) - *at).norm(), 1e-6);
  // Between epochs (midpoints of the 15-min table) the interpolant agrees with the independent
  // broadcast orbit as well as the tabulated epochs do.
  BroadcastOrbits orbits;
  orbits.add(read_rinex_nav(gnss_data("rtklib_testdata/brdc1820.10n")));
  orbits.finish();
  Rms mid;
  for (const SatId& sat : sp3.satellites())
    for (std::size_t i = 5; i + 5 < sp3.epochs().size(); ++i) {
      const GpsSeconds t = 0.5 * (sp3.epochs()[i] + sp3.epochs()[i + 1]);
      const auto precise = sp3.position(sat, t);
      const auto broadcast = orbits.position(sat, t);
      if (!precise || !broadcast) continue;
      mid.sum2 += (*broadcast - *precise).squaredNorm();
      ++mid.n;
    }
  EXPECT_GT(mid.n, 2000);
  EXPECT_LT(mid.value(), 3.0);
  EXPECT_FALSE(sp3.position(g05, sp3.epochs().back() + 1.0).has_value());
}

}  // namespace
}  // namespace umbra

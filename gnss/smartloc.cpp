#include "gnss/smartloc.hpp"

#include <fstream>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "gnss/epoch_emitter.hpp"
#include "gnss/geodesy.hpp"
#include "gnss/time.hpp"

namespace umbra::gnss {
namespace {

// Column names without their units and aliases: "Latitude (GT Lat) [deg]" -> "Latitude".
std::map<std::string, std::size_t> smartloc_columns(const std::string& line) {
  std::map<std::string, std::size_t> column;
  const auto names = csv::split_line(line, ';');
  for (std::size_t i = 0; i < names.size(); ++i)
    column.emplace(csv::trim(names[i].substr(0, names[i].find_first_of("(["))), i);
  return column;
}

constexpr const char *kGnss = "GNSS identifier", *kSv = "Satellite identifier",
                     *kCn0 = "Carrier-to-noise density ratio", *kNlos = "NLOS";
constexpr const char* kSmartlocColumns[] = {"GPSWeek",
                                            "GPSSecondsOfWeek",
                                            "Longitude",
                                            "Latitude",
                                            "Height above ellipsoid",
                                            kGnss,
                                            kSv,
                                            kCn0,
                                            kNlos};

// u-blox's gnssId names; SBAS (and anything else) has no orbit here.
std::optional<System> smartloc_system(const std::string& name) {
  if (name == "GPS") return System::gps;
  if (name == "Glonass" || name == "GLONASS") return System::glonass;
  if (name == "Galileo") return System::galileo;
  if (name == "BeiDou" || name == "Beidou") return System::beidou;
  if (name == "QZSS") return System::qzss;
  return std::nullopt;
}

}  // namespace

bool is_smartloc_raw(const std::filesystem::path& path) {
  std::ifstream in(path);
  LineReader lines(in, path.string());
  std::string line;
  if (!lines.next(line) || line.find(';') == std::string::npos) return false;
  const auto column = smartloc_columns(line);
  return column.count(kGnss) && column.count(kCn0) && column.count(kNlos);
}

ObservationStats observations_from_smartloc(const std::filesystem::path& path,
                                            const OrbitSource& orbits,
                                            const ObservationOptions& options,
                                            const std::function<void(const Observation&)>& sink,
                                            NlosFlags* flags) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  LineReader lines(in, path.string());
  std::string line;
  if (!lines.next(line)) fail("{}: empty file", path.string());
  const auto column = smartloc_columns(line);
  for (const char* name : kSmartlocColumns)
    if (!column.count(name))
      fail("{}:1: no '{}' column (a smartLoc raw export is expected)", path.string(), name);
  const std::size_t fields = csv::split_line(line, ';').size();

  struct Signal {
    GpsSeconds t;
    SatId sat;
    double cn0;
    Vec3 truth;
  };
  std::vector<Signal> signals;
  std::set<System> tracked;
  while (lines.next(line)) {
    const std::int64_t n = lines.line_number();
    if (csv::trim(line).empty()) continue;
    const auto f = csv::split_line(line, ';');
    if (f.size() < fields)
      fail("{}:{}: {} fields, the header has {} (a truncated row?)", path.string(), n, f.size(),
           fields);
    const auto number = [&](const char* name) {
      const std::string& text = f[column.at(name)];
      const auto v = csv::to_number(text);  // finite, or nothing
      if (!v) fail("{}:{}: {} '{}' is not a number", path.string(), n, name, text);
      return *v;
    };
    const auto system = smartloc_system(f[column.at(kGnss)]);
    if (!system) continue;  // SBAS
    const double sv = number(kSv);
    if (sv < 1 || sv > 63 || sv != std::floor(sv)) continue;  // GLONASS 255: slot unknown
    const SatId sat{*system, static_cast<int>(sv)};
    const double week = number("GPSWeek"), tow = number("GPSSecondsOfWeek");
    if (week < 0 || week > 9999 || week != std::floor(week) || tow < 0 || tow >= kSecondsPerWeek)
      fail("{}:{}: GPS week {} / second {} is not a GPS time", path.string(), n, week, tow);
    const double lat = number("Latitude"), lon = number("Longitude");
    if (std::abs(lat) > 90 || std::abs(lon) > 180)
      fail("{}:{}: ground truth {}, {} is not a latitude, longitude", path.string(), n, lat, lon);
    const double height = number("Height above ellipsoid");
    if (height < -1000 || height > 100000)
      fail("{}:{}: ground-truth height {} m is not near the ground", path.string(), n, height);
    const GpsSeconds t = gps_from_week_tow(static_cast<int>(week), tow);
    const Vec3 truth = ecef_from_geodetic({lat, lon, height});
    signals.push_back({t, sat, number(kCn0), truth});
    tracked.insert(*system);
    const std::string& flag = f[column.at(kNlos)];
    if (flag != "0" && flag != "1" && flag != "#")
      fail("{}:{}: NLOS '{}' is not 0, 1 or #", path.string(), n, flag);
    if (flags != nullptr && flag != "#") (*flags)[{t, sat}] = flag == "1";
  }
  if (signals.empty()) fail("{}: no GNSS signal rows after the header", path.string());

  ObservationStats stats;
  EpochEmitter emitter(orbits, options, sink, stats);
  emitter.track(tracked);
  std::vector<std::pair<SatId, double>> epoch;
  for (std::size_t i = 0; i < signals.size();) {
    const GpsSeconds t = signals[i].t;
    const Vec3 truth = signals[i].truth;  // every row has one
    epoch.clear();
    for (; i < signals.size() && signals[i].t == t; ++i)
      epoch.emplace_back(signals[i].sat, signals[i].cn0);
    emitter.epoch(t, emitter.receiver_at(t, [&] { return std::optional<Vec3>(truth); }), epoch);
  }
  require_orbit_coverage(path, stats);
  return stats;
}

}  // namespace umbra::gnss

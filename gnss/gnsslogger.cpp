#include "gnss/gnsslogger.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {
namespace {

// One record type's columns, by the names of its "# Type,..." header line.
class Columns {
 public:
  void set(const std::vector<std::string>& names) {
    index_.clear();
    for (std::size_t i = 1; i < names.size(); ++i) index_[names[i]] = i;
    count_ = names.size();
  }
  bool known() const { return count_ > 0; }
  std::size_t count() const { return count_; }
  // The first of the names present (columns were renamed between versions), or -1.
  long find(std::initializer_list<const char*> names) const {
    for (const char* n : names) {
      auto it = index_.find(n);
      if (it != index_.end()) return static_cast<long>(it->second);
    }
    return -1;
  }

 private:
  std::map<std::string, std::size_t> index_;
  std::size_t count_ = 0;
};

struct BadField {
  std::string column, text;
};

template <class T>
T parse(const std::vector<std::string>& f, long column, const char* name, bool required) {
  if (column < 0 || static_cast<std::size_t>(column) >= f.size() || f[column].empty()) {
    if (required) throw BadField{name, ""};
    return T{};
  }
  const std::string& text = f[static_cast<std::size_t>(column)];
  T v{};
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if constexpr (std::is_integral_v<T>) {
    auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec == std::errc() && ptr == last) return v;
    // GSDC exports write some integers as 1.37814834837619E+018: refuse, precision is gone.
    throw BadField{name, text};
  } else {
    auto [ptr, ec] = std::from_chars(first, last, v);
    if (ec != std::errc() || ptr != last || !std::isfinite(v)) throw BadField{name, text};
    return v;
  }
}

}  // namespace

std::optional<SatId> android_satellite(int constellation, int svid) {
  switch (constellation) {
    case 1:
      return SatId{System::gps, svid};
    case 2:
      return SatId{System::sbas, svid - 100};
    case 3:
      if (svid >= 1 && svid <= 27) return SatId{System::glonass, svid};
      return std::nullopt;  // 93-106: frequency channel + 100, slot unknown
    case 4:
      return SatId{System::qzss, svid >= 193 ? svid - 192 : svid};
    case 5:
      return SatId{System::beidou, svid};
    case 6:
      return SatId{System::galileo, svid};
    case 7:
      return SatId{System::irnss, svid};
    default:
      return std::nullopt;
  }
}

std::int64_t GnssLoggerRaw::gps_time_ns() const {
  return time_nanos - full_bias_nanos + std::llround(time_offset_nanos - bias_nanos);
}

GpsSeconds GnssLoggerRaw::gps_time() const {
  const std::int64_t whole = time_nanos - full_bias_nanos;  // exact in 64 bits
  const std::int64_t seconds = whole / 1000000000;
  const double rest_ns =
      static_cast<double>(whole - seconds * 1000000000) + time_offset_nanos - bias_nanos;
  return static_cast<double>(seconds) + rest_ns * 1e-9;
}

GnssLoggerLog read_gnsslogger(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  GnssLoggerLog log;
  Columns raw, fix, status;
  std::string line;
  int n = 0;
  bool any_header = false;
  while (getline_capped(in, line, path.string(), n + 1)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string body = csv::trim(line.substr(1));
      if (body.rfind("Version:", 0) == 0) log.version = csv::trim(body.substr(8));
      const std::vector<std::string> names = csv::split_line(body);
      if (names.empty()) continue;
      if (names[0] == "Raw") raw.set(names), any_header = true;
      if (names[0] == "Fix") fix.set(names), any_header = true;
      if (names[0] == "Status") status.set(names), any_header = true;
      continue;
    }
    const std::vector<std::string> f = csv::split_line(line);
    const std::string& type = f[0];
    Columns* columns = type == "Raw"      ? &raw
                       : type == "Fix"    ? &fix
                       : type == "Status" ? &status
                                          : nullptr;
    if (columns == nullptr) continue;  // Agc, UncalAccel, Nav, ... are not read
    if (!columns->known())
      fail("{}:{}: a {} row before its '# {},...' header line (unknown log version?)",
           path.string(), n, type, type);
    if (f.size() > columns->count() &&
        std::any_of(f.begin() + static_cast<long>(columns->count()), f.end(),
                    [](const std::string& x) { return !x.empty(); })) {
      // An extra comma shifts every later field: no value of the row can be trusted.
      if (log.unreadable_rows++ == 0) log.first_unreadable_line = n;
      continue;
    }
    if (f.size() < columns->count()) {
      // A log whose app was stopped mid-write ends in a partial line: skipped and counted.
      // A short Raw row anywhere else is a damaged file.
      const bool last_line = in.peek() == std::ifstream::traits_type::eof();
      if (type == "Raw" && last_line) {
        log.truncated_last_line = n;
        continue;
      }
      if (type == "Raw")
        fail("{}:{}: a Raw row of {} fields, its header has {} (truncated line?)", path.string(), n,
             f.size(), columns->count());
      if (log.unreadable_rows++ == 0) log.first_unreadable_line = n;
      continue;
    }
    try {
      if (type == "Raw") {
        const Columns& c = raw;
        GnssLoggerRaw r;
        r.line = n;
        r.time_nanos = parse<std::int64_t>(f, c.find({"TimeNanos"}), "TimeNanos", true);
        const long bias_col = c.find({"FullBiasNanos"});
        if (bias_col < 0 || f[static_cast<std::size_t>(bias_col)].empty()) {
          ++log.raw_without_gps_time;
          continue;
        }
        r.full_bias_nanos = parse<std::int64_t>(f, bias_col, "FullBiasNanos", true);
        // Android: TimeNanos >= 0 and FullBiasNanos < 0; bounded so their difference (GPS ns,
        // ~1.4e18 today) cannot overflow 64 bits.
        if (r.time_nanos < 0 || r.time_nanos > 1000000000000000000 || r.full_bias_nanos > 0 ||
            r.full_bias_nanos < -4000000000000000000)
          fail("{}:{}: Raw TimeNanos {} / FullBiasNanos {} are not a phone clock", path.string(), n,
               r.time_nanos, r.full_bias_nanos);
        r.bias_nanos = parse<double>(f, c.find({"BiasNanos"}), "BiasNanos", false);
        r.time_offset_nanos =
            parse<double>(f, c.find({"TimeOffsetNanos"}), "TimeOffsetNanos", false);
        r.svid = parse<int>(f, c.find({"Svid"}), "Svid", true);
        r.constellation = parse<int>(f, c.find({"ConstellationType"}), "ConstellationType", true);
        r.cn0_dbhz = parse<double>(f, c.find({"Cn0DbHz"}), "Cn0DbHz", true);
        r.carrier_hz =
            parse<double>(f, c.find({"CarrierFrequencyHz"}), "CarrierFrequencyHz", false);
        r.received_sv_time_nanos =
            parse<std::int64_t>(f, c.find({"ReceivedSvTimeNanos"}), "ReceivedSvTimeNanos", false);
        r.state = parse<int>(f, c.find({"State"}), "State", false);
        r.sat = android_satellite(r.constellation, r.svid);
        log.raw.push_back(r);
      } else if (type == "Fix") {
        const Columns& c = fix;
        GnssLoggerFix x;
        x.line = n;
        x.provider = f[1];
        x.lat_deg = parse<double>(f, c.find({"LatitudeDegrees", "Latitude"}), "Latitude", true);
        x.lon_deg = parse<double>(f, c.find({"LongitudeDegrees", "Longitude"}), "Longitude", true);
        x.altitude_m = parse<double>(f, c.find({"AltitudeMeters", "Altitude"}), "Altitude", false);
        x.accuracy_m = parse<double>(f, c.find({"AccuracyMeters", "Accuracy"}), "Accuracy", false);
        x.unix_ms = parse<std::int64_t>(f, c.find({"UnixTimeMillis", "(UTC)TimeInMs"}),
                                        "UnixTimeMillis", true);
        log.fixes.push_back(x);
      } else {
        const Columns& c = status;
        GnssLoggerStatus s;
        s.line = n;
        s.unix_ms = parse<std::int64_t>(f, c.find({"UnixTimeMillis"}), "UnixTimeMillis", false);
        s.sat = android_satellite(
            parse<int>(f, c.find({"ConstellationType"}), "ConstellationType", true),
            parse<int>(f, c.find({"Svid"}), "Svid", true));
        s.carrier_hz =
            parse<double>(f, c.find({"CarrierFrequencyHz"}), "CarrierFrequencyHz", false);
        s.cn0_dbhz = parse<double>(f, c.find({"Cn0DbHz"}), "Cn0DbHz", false);
        s.az_deg = parse<double>(f, c.find({"AzimuthDegrees"}), "AzimuthDegrees", true);
        s.el_deg = parse<double>(f, c.find({"ElevationDegrees"}), "ElevationDegrees", true);
        s.used_in_fix = parse<int>(f, c.find({"UsedInFix"}), "UsedInFix", false) != 0;
        log.status.push_back(s);
      }
    } catch (const BadField& bad) {
      if (type == "Raw")
        fail("{}:{}: Raw {} '{}' is {}", path.string(), n, bad.column, bad.text,
             bad.text.empty() ? "missing" : "not a number of its type");
      if (log.unreadable_rows++ == 0) log.first_unreadable_line = n;
    }
  }
  if (!any_header)
    fail(
        "{}: no '# Raw', '# Fix' or '# Status' header line: not a GnssLogger log (or an "
        "unknown version)",
        path.string());
  return log;
}

}  // namespace umbra::gnss

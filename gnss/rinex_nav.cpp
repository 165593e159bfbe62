#include "gnss/rinex_nav.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>

#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {
namespace {

class NavReader {
 public:
  explicit NavReader(const std::filesystem::path& path) : path_(path), in_(path) {
    if (!in_) fail("{}: cannot open", path.string());
  }

  bool next(std::string& line) {
    if (!getline_capped(in_, line, path_.string(), line_number_ + 1)) return false;
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  int line_number() const { return line_number_; }
  // Errors name this line (a record's fields are parsed after all its lines are read).
  void report_line(int line) { report_line_ = line; }

  template <class... Args>
  [[noreturn]] void error(fmt::format_string<Args...> format, Args&&... args) const {
    fail("{}:{}: {}", path_.string(), report_line_ > 0 ? report_line_ : line_number_,
         fmt::format(format, std::forward<Args>(args)...));
  }

  // A D19.12 field (RINEX writes 'D' or 'E' exponents); blank is 0.
  double number(const std::string& line, std::size_t start, std::size_t width = 19) const {
    if (start >= line.size()) return 0.0;
    std::string field = line.substr(start, width);
    for (char& c : field)
      if (c == 'D' || c == 'd') c = 'E';
    std::size_t b = field.find_first_not_of(' ');
    if (b == std::string::npos) return 0.0;
    const std::size_t e = field.find_last_not_of(' ');
    double value = 0.0;
    const char* first = field.data() + b;
    const char* last = field.data() + e + 1;
    if (*first == '+') ++first;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last || !std::isfinite(value))
      error("'{}' in columns {}-{} is not a number", field, start + 1, start + width);
    return value;
  }
  int integer(const std::string& line, std::size_t start, std::size_t width) const {
    const double v = number(line, start, width);
    if (v != std::floor(v) || std::fabs(v) > 1e9)
      error("'{}' is not an integer", line.substr(start, width));
    return static_cast<int>(v);
  }

 private:
  std::filesystem::path path_;
  std::ifstream in_;
  int line_number_ = 0;
  int report_line_ = 0;
};

struct Header {
  double version = 0;
  char file_type = 'N';  // N: GPS nav (2.x) or any nav (3.x); G: GLONASS nav (2.x)
  char system = 'G';     // 3.x: G, R, E, C, J, S, I or M (mixed)
};

Header read_header(NavReader& r) {
  std::string line;
  Header h;
  bool have_version = false;
  while (r.next(line)) {
    const std::string label = line.size() > 60 ? line.substr(60) : "";
    if (label.rfind("RINEX VERSION / TYPE", 0) == 0) {
      h.version = r.number(line, 0, 9);
      h.file_type = line.size() > 20 ? line[20] : ' ';
      h.system = line.size() > 40 ? line[40] : ' ';
      have_version = true;
      if (h.version < 2.0 || h.version >= 4.0)
        r.error("RINEX version {:g} is not supported (2.x and 3.x navigation files are)",
                h.version);
      if (h.file_type != 'N' && h.file_type != 'G')
        r.error("file type '{}' is not a navigation file (N, or G for GLONASS 2.x)", h.file_type);
    } else if (label.rfind("END OF HEADER", 0) == 0) {
      if (!have_version) r.error("END OF HEADER before RINEX VERSION / TYPE");
      return h;
    } else if (!have_version) {
      r.error("not a RINEX file: the first line has no RINEX VERSION / TYPE label");
    }
  }
  r.error("the file ends inside the header (no END OF HEADER)");
}

// Calendar of a record's epoch line; RINEX 2 writes two-digit years (80-99: 19xx).
Calendar epoch(NavReader& r, const std::string& line, bool v3) {
  Calendar c;
  if (v3) {
    c.year = r.integer(line, 4, 4);
    c.month = r.integer(line, 9, 2);
    c.day = r.integer(line, 12, 2);
    c.hour = r.integer(line, 15, 2);
    c.minute = r.integer(line, 18, 2);
    c.second = r.number(line, 21, 2);
  } else {
    const int yy = r.integer(line, 2, 3);
    c.year = yy < 80 ? 2000 + yy : 1900 + yy;
    c.month = r.integer(line, 5, 3);
    c.day = r.integer(line, 8, 3);
    c.hour = r.integer(line, 11, 3);
    c.minute = r.integer(line, 14, 3);
    c.second = r.number(line, 17, 5);
  }
  if (c.month < 1 || c.month > 12 || c.day < 1 || c.day > 31 || c.hour > 23 || c.minute > 59 ||
      c.second < 0 || c.second >= 61)
    r.error("epoch {}-{}-{} {}:{}:{} is not a date", c.year, c.month, c.day, c.hour, c.minute,
            c.second);
  return c;
}

// Broadcast-orbit values of a record: 3 on the epoch line, 4 per continuation line.
std::vector<double> values(NavReader& r, const std::vector<std::string>& lines, bool v3,
                           int start_line) {
  const std::size_t first = v3 ? 23 : 22, indent = v3 ? 4 : 3;
  std::vector<double> v;
  r.report_line(start_line);
  for (int i = 0; i < 3; ++i) v.push_back(r.number(lines[0], first + 19 * i));
  for (std::size_t l = 1; l < lines.size(); ++l) {
    r.report_line(start_line + static_cast<int>(l));
    for (int i = 0; i < 4; ++i) v.push_back(r.number(lines[l], indent + 19 * i));
  }
  r.report_line(0);
  return v;
}

KeplerEphemeris kepler(SatId sat, const Calendar& toc_calendar, const std::vector<double>& v,
                       int start_line) {
  KeplerEphemeris e;
  e.sat = sat;
  e.source_line = start_line;
  const bool bds = sat.system == System::beidou;
  // Epochs are in the system's time: BDT for BeiDou, GPST (= Galileo system time) otherwise.
  e.toc = gps_from_calendar(toc_calendar) + (bds ? kBdtToGpst : 0.0);
  e.af0 = v[0], e.af1 = v[1], e.af2 = v[2];
  e.iode = static_cast<int>(v[3]);
  e.crs = v[4], e.delta_n = v[5], e.m0 = v[6];
  e.cuc = v[7], e.e = v[8], e.cus = v[9], e.sqrt_a = v[10];
  e.toe_sow = v[11], e.cic = v[12], e.omega0 = v[13], e.cis = v[14];
  e.i0 = v[15], e.crc = v[16], e.omega = v[17], e.omega_dot = v[18];
  e.idot = v[19];
  const int week = static_cast<int>(v[21]);  // GPS week; Galileo's aligned to it; BDT week
  e.health = static_cast<int>(v[24]);
  e.tgd = v[25];
  e.toe = bds ? gps_from_week_tow(week + 1356, e.toe_sow) + kBdtToGpst
              : gps_from_week_tow(week, e.toe_sow);
  // The week field can belong to the transmission rather than to toe: keep toe near toc.
  if (e.toe - e.toc > kSecondsPerWeek / 2) e.toe -= kSecondsPerWeek;
  if (e.toc - e.toe > kSecondsPerWeek / 2) e.toe += kSecondsPerWeek;
  return e;
}

GlonassEphemeris glonass(SatId sat, const Calendar& utc, const std::vector<double>& v,
                         int start_line) {
  GlonassEphemeris e;
  e.sat = sat;
  e.source_line = start_line;
  e.toe = gps_from_utc(utc);  // RINEX gives tb as UTC
  e.tau_n = -v[0];            // RINEX stores -TauN
  e.gamma_n = v[1];
  e.position_m = Vec3(v[3], v[7], v[11]) * 1e3;
  e.velocity_mps = Vec3(v[4], v[8], v[12]) * 1e3;
  e.acceleration_mps2 = Vec3(v[5], v[9], v[13]) * 1e3;
  e.health = static_cast<int>(v[6]);
  e.frequency = static_cast<int>(v[10]);
  return e;
}

// Lines per record for the systems umbra reads: epoch line + broadcast-orbit lines.
int record_lines(System system, double version) {
  if (system == System::glonass) return version >= 3.05 ? 5 : 4;
  return 8;
}

}  // namespace

NavFile read_rinex_nav(const std::filesystem::path& path) {
  NavReader r(path);
  const Header h = read_header(r);
  NavFile nav;
  nav.version = h.version;
  const bool v3 = h.version >= 3.0;
  std::string line;
  std::optional<std::string> pending;  // a RINEX 3 epoch line read while closing the last record
  int pending_line = 0;
  while (true) {
    int start_line = 0;
    if (pending) {
      line = *pending;
      start_line = pending_line;
      pending.reset();
    } else if (!r.next(line)) {
      break;
    } else {
      start_line = r.line_number();
    }
    if (line.find_first_not_of(' ') == std::string::npos) continue;
    SatId sat;
    if (v3) {
      const auto id = parse_sat_id(line.substr(0, 3));
      if (!id)
        r.error("'{}' does not start a record (system letter and number expected)",
                line.substr(0, 3));
      sat = *id;
    } else {
      sat = {h.file_type == 'G' ? System::glonass : System::gps, r.integer(line, 0, 2)};
      if (sat.prn < 1) r.error("satellite number '{}' is not one", line.substr(0, 2));
    }
    std::vector<std::string> lines = {line};
    if (v3) {
      // Continuation lines start with spaces; the next record starts with its system letter.
      while (r.next(line)) {
        if (!line.empty() && line[0] != ' ') {
          pending = line;
          pending_line = r.line_number();
          break;
        }
        lines.push_back(line);
      }
    } else {
      const int expected = record_lines(sat.system, h.version);
      while (static_cast<int>(lines.size()) < expected && r.next(line)) lines.push_back(line);
    }
    if (sat.system != System::gps && sat.system != System::glonass &&
        sat.system != System::galileo && sat.system != System::beidou &&
        sat.system != System::qzss) {
      ++nav.skipped[static_cast<char>(sat.system)];
      continue;
    }
    const int expected = record_lines(sat.system, h.version);
    if (static_cast<int>(lines.size()) < expected)
      r.error("the {} record of {} has {} lines, {} expected (truncated file?)",
              system_name(sat.system), sat.str(), lines.size(), expected);
    lines.resize(static_cast<std::size_t>(expected));
    r.report_line(start_line);
    const Calendar when = epoch(r, lines[0], v3);
    r.report_line(0);
    const std::vector<double> v = values(r, lines, v3, start_line);
    // Fields read as integers (IODE, week, health; GLONASS health and channel).
    const std::vector<int> integers =
        sat.system == System::glonass ? std::vector<int>{6, 10} : std::vector<int>{3, 21, 24};
    for (int i : integers)
      if (!(std::fabs(v[static_cast<std::size_t>(i)]) < 1e6)) {
        r.report_line(start_line + (i + 1) / 4);
        r.error("{} record of {}: field {} = {:g} is not a plausible integer",
                system_name(sat.system), sat.str(), i + 1, v[static_cast<std::size_t>(i)]);
      }
    if (sat.system == System::glonass)
      nav.glonass.push_back(glonass(sat, when, v, start_line));
    else
      nav.kepler.push_back(kepler(sat, when, v, start_line));
  }
  return nav;
}

}  // namespace umbra::gnss

#include "gnss/rinex_obs.hpp"

#include <charconv>
#include <cmath>
#include <functional>
#include <limits>

#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string trim(const std::string& s) {
  const std::size_t b = s.find_first_not_of(' ');
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(' ') - b + 1);
}

std::string columns(const std::string& line, std::size_t start, std::size_t width) {
  return start < line.size() ? line.substr(start, width) : std::string();
}

}  // namespace

template <class... Args>
void RinexObsReader::error(fmt::format_string<Args...> format, Args&&... args) const {
  fail("{}:{}: {}", path_.string(), line_, fmt::format(format, std::forward<Args>(args)...));
}

RinexObsReader::RinexObsReader(const std::filesystem::path& path) : path_(path), in_(path) {
  if (!in_) fail("{}: cannot open", path.string());
  const std::string name = path.filename().string();
  if (name.ends_with(".gz") || name.ends_with(".Z") || name.ends_with(".zip"))
    fail("{}: compressed RINEX is not read directly; decompress it first (gunzip / uncompress)",
         path.string());
  if (name.ends_with(".crx") || name.ends_with("d") || name.ends_with("D")) {
    std::string first;
    getline_capped(in_, first, path.string(), 1);
    if (first.find("CRINEX") != std::string::npos)
      fail("{}: Hatanaka-compressed RINEX (CRINEX); convert it with crx2rnx first", path.string());
    in_.seekg(0);
  }
  read_header();
}

bool RinexObsReader::read_line(std::string& line) {
  if (!getline_capped(in_, line, path_.string(), line_ + 1)) return false;
  ++line_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

void RinexObsReader::read_header() {
  std::string line;
  bool have_version = false;
  std::optional<System> continuing;  // a SYS / # / OBS TYPES list continued on the next line
  int remaining = 0;
  std::vector<std::string> v2_types;
  int v2_count = 0;
  while (read_line(line)) {
    const std::string label = trim(columns(line, 60, 20));
    if (!have_version) {
      if (label != "RINEX VERSION / TYPE")
        error("not a RINEX file: the first line has no RINEX VERSION / TYPE label");
      double version = 0;
      const std::string v = trim(columns(line, 0, 9));
      const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), version);
      if (ec != std::errc()) error("'{}' is not a RINEX version", v);
      if (version < 2.0 || version >= 4.0)
        error("RINEX version {:g} is not supported (2.10, 2.11 and 3.0x observation files are)",
              version);
      if (columns(line, 20, 1) != "O")
        error("file type '{}' is not an observation file (O)", columns(line, 20, 1));
      header_.version = version;
      const std::string sys = columns(line, 40, 1);
      header_.system = sys.empty() || sys == " " ? 'G' : sys[0];
      have_version = true;
      continue;
    }
    if (label == "END OF HEADER") {
      if (header_.version < 3.0) {
        if (static_cast<int>(v2_types.size()) != v2_count)
          error("# / TYPES OF OBSERV lists {} types, {} announced", v2_types.size(), v2_count);
        for (System s : {System::gps, System::glonass, System::galileo, System::beidou,
                         System::qzss, System::sbas, System::irnss})
          header_.types[s] = v2_types;
      }
      if (header_.types.empty()) error("the header lists no observation types");
      return;
    }
    if (label == "# / TYPES OF OBSERV") {
      if (v2_types.empty()) v2_count = std::atoi(columns(line, 0, 6).c_str());
      for (int i = 0; i < 9 && static_cast<int>(v2_types.size()) < v2_count; ++i) {
        const std::string t = trim(columns(line, 6 + 6 * i, 6));
        if (!t.empty()) v2_types.push_back(t);
      }
    } else if (label == "SYS / # / OBS TYPES") {
      if (line[0] != ' ') {
        const auto system = system_from_letter(line[0]);
        if (!system) error("unknown satellite system '{}'", line[0]);
        continuing = system;
        remaining = std::atoi(columns(line, 3, 3).c_str());
        if (remaining <= 0) error("{} observation types announced", remaining);
      } else if (!continuing) {
        error("a continuation of SYS / # / OBS TYPES without its first line");
      }
      for (int i = 0; i < 13 && remaining > 0; ++i, --remaining) {
        const std::string t = trim(columns(line, 7 + 4 * i, 3));
        if (t.empty()) error("{} observation types missing", remaining);
        header_.types[*continuing].push_back(t);
      }
    } else if (label == "APPROX POSITION XYZ") {
      const Vec3 p(std::atof(columns(line, 0, 14).c_str()),
                   std::atof(columns(line, 14, 14).c_str()),
                   std::atof(columns(line, 28, 14).c_str()));
      if (p.norm() > 1e6) header_.approx_position = p;
    } else if (label == "INTERVAL") {
      header_.interval_s = std::atof(columns(line, 0, 10).c_str());
    }
  }
  error("the file ends inside the header (no END OF HEADER)");
}

int RinexObsReader::type_index(System system, const std::string& type) const {
  auto it = header_.types.find(system);
  if (it == header_.types.end()) return -1;
  for (std::size_t i = 0; i < it->second.size(); ++i)
    if (it->second[i] == type) return static_cast<int>(i);
  return -1;
}

std::map<System, int> RinexObsReader::cn0_columns() const {
  std::map<System, int> out;
  for (const auto& [system, types] : header_.types) {
    const bool recorded = header_.version >= 3.0 || header_.system == 'M' ||
                          static_cast<char>(system) == header_.system;
    if (!recorded) continue;
    const std::string t = cn0_type(system);
    out[system] = t.empty() ? -1 : type_index(system, t);
  }
  return out;
}

std::vector<std::pair<SatId, double>> RinexObsReader::signals_of(
    const ObsEpoch& epoch, const std::map<System, int>& columns) {
  std::vector<std::pair<SatId, double>> out;
  for (const SatObservation& s : epoch.sats) {
    const auto index = columns.find(s.sat.system);
    if (index != columns.end())
      out.emplace_back(s.sat,
                       index->second < 0 ? NAN : s.values[static_cast<std::size_t>(index->second)]);
  }
  return out;
}

std::string RinexObsReader::cn0_type(System system) const {
  auto it = header_.types.find(system);
  if (it == header_.types.end()) return "";
  for (const std::string& t : it->second)
    if (t.rfind("S1", 0) == 0) return t;
  if (system == System::beidou)
    for (const std::string& t : it->second)
      if (t.rfind("S2", 0) == 0) return t;
  return "";
}

bool RinexObsReader::next(ObsEpoch& epoch) {
  return header_.version < 3.0 ? next_v2(epoch) : next_v3(epoch);
}

namespace {

// One F14.3 value with its LLI and signal-strength digits (16 columns); blank: NaN.
void read_value(const std::string& line, std::size_t start, double& value, std::uint8_t& lli,
                std::uint8_t& ssi, const std::function<void(const std::string&)>& bad) {
  const std::string field = columns(line, start, 14);
  const std::string t = trim(field);
  value = kNaN;
  lli = 0;
  if (!t.empty()) {
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), value);
    if (ec != std::errc() || ptr != t.data() + t.size()) bad(t);
  }
  const std::string l = columns(line, start + 14, 1);
  if (!l.empty() && l[0] >= '0' && l[0] <= '9') lli = static_cast<std::uint8_t>(l[0] - '0');
  const std::string q = columns(line, start + 15, 1);
  ssi = !q.empty() && q[0] >= '0' && q[0] <= '9' ? static_cast<std::uint8_t>(q[0] - '0') : 0;
}

Calendar parse_epoch(const std::string& text, bool two_digit_year,
                     const std::function<void(const std::string&)>& bad) {
  // "yy mm dd hh mm ss.sssssss" (RINEX 2) or "yyyy mm dd hh mm ss.sssssss" (RINEX 3).
  Calendar c;
  int fields[5];
  double second = 0;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (int i = 0; i < 5; ++i) {
    while (p < end && *p == ' ') ++p;
    const auto [q, ec] = std::from_chars(p, end, fields[i]);
    if (ec != std::errc()) bad(text);
    p = q;
  }
  while (p < end && *p == ' ') ++p;
  const auto [q, ec] = std::from_chars(p, end, second);
  if (ec != std::errc()) bad(text);
  c.year = two_digit_year ? (fields[0] < 80 ? 2000 + fields[0] : 1900 + fields[0]) : fields[0];
  c.month = fields[1];
  c.day = fields[2];
  c.hour = fields[3];
  c.minute = fields[4];
  c.second = second;
  if (c.month < 1 || c.month > 12 || c.day < 1 || c.day > 31 || c.hour > 23 || c.minute > 59 ||
      !(c.second >= 0 && c.second < 61) || c.year < 1980 || c.year > 2200)
    bad(text);
  return c;
}

}  // namespace

bool RinexObsReader::next_v2(ObsEpoch& epoch) {
  std::string line;
  const auto bad = [&](const std::string& what) { error("'{}' is not a valid field", what); };
  while (read_line(line)) {
    if (trim(line).empty()) continue;
    const int flag = std::atoi(columns(line, 28, 1).c_str());
    const int count = std::atoi(columns(line, 29, 3).c_str());
    if (flag >= 2) {  // event records: `count` header or cycle-slip lines follow
      for (int i = 0; i < count; ++i)
        if (!read_line(line)) error("the file ends inside an event record");
      continue;
    }
    if (count <= 0 || count > 999) error("'{}' is not a satellite count", columns(line, 29, 3));
    epoch.time = gps_from_calendar(parse_epoch(columns(line, 0, 26), true, bad));
    epoch.flag = flag;
    std::vector<SatId> sats;
    std::string list = columns(line, 32, 36);
    while (static_cast<int>(sats.size()) < count) {
      for (std::size_t i = 0; i + 3 <= list.size() && static_cast<int>(sats.size()) < count;
           i += 3) {
        std::string id = list.substr(i, 3);
        if (id[0] == ' ') id[0] = header_.system == 'M' ? 'G' : header_.system;
        const auto sat = parse_sat_id(id);
        if (!sat) error("'{}' is not a satellite", list.substr(i, 3));
        sats.push_back(*sat);
      }
      if (static_cast<int>(sats.size()) < count) {
        if (!read_line(line)) error("the file ends inside an epoch's satellite list");
        list = columns(line, 32, 36);
      }
    }
    epoch.sats.resize(sats.size());
    for (std::size_t s = 0; s < sats.size(); ++s) {
      SatObservation& o = epoch.sats[s];
      o.sat = sats[s];
      const std::size_t n = header_.types.at(o.sat.system).size();
      o.values.assign(n, kNaN);
      o.lli.assign(n, 0);
      o.ssi.assign(n, 0);
      for (std::size_t k = 0; k < n; ++k) {
        if (k % 5 == 0 && !read_line(line))
          error("the file ends inside the observations of {} (truncated?)", o.sat.str());
        read_value(line, 16 * (k % 5), o.values[k], o.lli[k], o.ssi[k], bad);
      }
    }
    return true;
  }
  return false;
}

bool RinexObsReader::next_v3(ObsEpoch& epoch) {
  std::string line;
  const auto bad = [&](const std::string& what) { error("'{}' is not a valid field", what); };
  while (read_line(line)) {
    if (trim(line).empty()) continue;
    if (line[0] != '>') error("an epoch record starting with '>' expected");
    const int flag = std::atoi(columns(line, 31, 1).c_str());
    const int count = std::atoi(columns(line, 32, 3).c_str());
    if (flag >= 2) {
      for (int i = 0; i < count; ++i)
        if (!read_line(line)) error("the file ends inside an event record");
      continue;
    }
    if (count < 0 || count > 999) error("'{}' is not a satellite count", columns(line, 32, 3));
    epoch.time = gps_from_calendar(parse_epoch(columns(line, 2, 27), false, bad));
    epoch.flag = flag;
    epoch.sats.resize(static_cast<std::size_t>(count));
    for (int s = 0; s < count; ++s) {
      if (!read_line(line)) error("the file ends inside an epoch ({} of {} satellites)", s, count);
      const auto sat = parse_sat_id(columns(line, 0, 3));
      if (!sat) error("'{}' is not a satellite", columns(line, 0, 3));
      auto types = header_.types.find(sat->system);
      if (types == header_.types.end())
        error("{} has no observation types in the header", sat->str());
      SatObservation& o = epoch.sats[static_cast<std::size_t>(s)];
      o.sat = *sat;
      const std::size_t n = types->second.size();
      o.values.assign(n, kNaN);
      o.lli.assign(n, 0);
      o.ssi.assign(n, 0);
      for (std::size_t k = 0; k < n; ++k)
        read_value(line, 3 + 16 * k, o.values[k], o.lli[k], o.ssi[k], bad);
    }
    return true;
  }
  return false;
}

}  // namespace umbra::gnss

#include "gnss/observation_csv.hpp"

#include <cmath>
#include <fstream>
#include <map>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {

std::vector<Observation> read_observation_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  std::string line;
  LineReader lines(in, path.string());
  if (!lines.next(line)) fail("{}: empty file (an observation CSV needs a header)", path.string());
  if (!line.empty() && line.back() == '\r') line.pop_back();
  const std::vector<std::string> header = csv::split_line(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  const char* needed[] = {"gps_week", "tow_s", "sat",  "az_deg", "el_deg",
                          "cn0_dbhz", "rx_x",  "rx_y", "rx_z"};
  for (const char* name : needed)
    if (!column.count(name))
      fail("{}:1: no '{}' column (an observation CSV as `umbra obs` writes it is expected)",
           path.string(), name);
  std::vector<Observation> rows;
  int n = 1;
  while (lines.next(line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    const std::vector<std::string> f = csv::split_line(line);
    if (f.size() < header.size())
      fail("{}:{}: {} fields, the header has {}", path.string(), n, f.size(), header.size());
    const auto number = [&](const char* name, bool optional = false) -> double {
      const std::string& text = f[column.at(name)];
      if (text.empty()) {
        if (optional) return NAN;
        fail("{}:{}: {} is empty", path.string(), n, name);
      }
      const auto v = csv::to_number(text);
      if (!v) fail("{}:{}: {} '{}' is not a number", path.string(), n, name, text);
      return *v;
    };
    Observation o;
    const double week = number("gps_week"), tow = number("tow_s");
    if (week < 0 || week > 1e5 || week != std::floor(week) || tow < 0 || tow >= kSecondsPerWeek)
      fail("{}:{}: gps_week {} / tow_s {} is not a GPS time", path.string(), n, week, tow);
    o.time = gps_from_week_tow(static_cast<int>(week), tow);
    const auto sat = parse_sat_id(f[column.at("sat")]);
    if (!sat)
      fail("{}:{}: '{}' is not a satellite (like G05)", path.string(), n, f[column.at("sat")]);
    o.sat = *sat;
    o.az_deg = number("az_deg");
    o.el_deg = number("el_deg");
    if (o.az_deg < 0 || o.az_deg >= 360 || o.el_deg < -90 || o.el_deg > 90)
      fail("{}:{}: azimuth {} / elevation {} out of range", path.string(), n, o.az_deg, o.el_deg);
    o.cn0_dbhz = number("cn0_dbhz", true);
    o.receiver = Vec3(number("rx_x"), number("rx_y"), number("rx_z"));
    rows.push_back(o);
  }
  if (rows.empty()) fail("{}: no observations after the header", path.string());
  return rows;
}

}  // namespace umbra::gnss

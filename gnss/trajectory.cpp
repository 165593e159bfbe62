#include "gnss/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {

Trajectory Trajectory::read_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  std::string line;
  LineReader lines(in, path.string());
  if (!lines.next(line)) fail("{}: empty file (a trajectory CSV needs a header)", path.string());
  std::map<std::string, std::size_t> col;
  const auto header = csv::split_line(line);
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  const bool ecef = col.count("x") && col.count("y") && col.count("z");
  const bool geodetic = col.count("lat_deg") && col.count("lon_deg") && col.count("height_m");
  if (!col.count("tow_s") || (!ecef && !geodetic))
    fail("{}:1: a trajectory needs tow_s and either x,y,z (ECEF m) or lat_deg,lon_deg,height_m",
         path.string());
  Trajectory t;
  t.week_known_ = col.count("gps_week") > 0;
  int n = 1;
  while (lines.next(line)) {
    ++n;
    if (line.empty() || line == "\r") continue;
    const auto f = csv::split_line(line);
    const auto number = [&](const char* name) {
      const std::size_t i = col.at(name);
      if (i >= f.size()) fail("{}:{}: no {} value", path.string(), n, name);
      const auto v = csv::to_number(f[i]);
      if (!v) fail("{}:{}: {} '{}' is not a number", path.string(), n, name, f[i]);
      return *v;
    };
    const double tow = number("tow_s");
    const double week = t.week_known_ ? number("gps_week") : 0.0;
    if (tow < 0 || tow >= kSecondsPerWeek || week < 0 || week > 1e5)
      fail("{}:{}: not a GPS time", path.string(), n);
    const double time = t.week_known_ ? gps_from_week_tow(static_cast<int>(week), tow) : tow;
    if (!t.times_.empty() && time <= t.times_.back())
      fail("{}:{}: times must increase", path.string(), n);
    t.times_.push_back(time);
    t.positions_.push_back(
        ecef ? Vec3(number("x"), number("y"), number("z"))
             : ecef_from_geodetic({number("lat_deg"), number("lon_deg"), number("height_m")}));
    if (t.positions_.back().norm() < 6.0e6 || t.positions_.back().norm() > 6.5e6)
      fail("{}:{}: the position is not on the Earth's surface", path.string(), n);
  }
  if (t.times_.empty()) fail("{}: no trajectory points after the header", path.string());
  return t;
}

std::optional<Vec3> Trajectory::at(GpsSeconds time, double max_gap_s) const {
  const double t = week_known_ ? time : time_of_week(time);
  if (times_.empty() || t < times_.front() || t > times_.back()) return std::nullopt;
  const auto it = std::lower_bound(times_.begin(), times_.end(), t);
  const std::size_t j = static_cast<std::size_t>(it - times_.begin());
  if (times_[j] == t) return positions_[j];
  const std::size_t i = j - 1;
  if (times_[j] - times_[i] > max_gap_s) return std::nullopt;
  const double u = (t - times_[i]) / (times_[j] - times_[i]);
  return Vec3(positions_[i] + u * (positions_[j] - positions_[i]));
}

}  // namespace umbra::gnss

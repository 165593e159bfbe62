#include "gnss/sp3.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <string>

#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::gnss {
namespace {

constexpr int kLagrangePoints = 10;

double field(const std::string& line, std::size_t start, std::size_t width,
             const std::filesystem::path& path, int line_number) {
  if (start >= line.size())
    fail("{}:{}: the line ends before column {}", path.string(), line_number, start + 1);
  const std::string f = line.substr(start, width);
  const std::size_t b = f.find_first_not_of(' ');
  if (b == std::string::npos)
    fail("{}:{}: columns {}-{} are blank", path.string(), line_number, start + 1, start + width);
  const std::size_t e = f.find_last_not_of(' ');
  double v = 0;
  const auto [ptr, ec] = std::from_chars(f.data() + b, f.data() + e + 1, v);
  if (ec != std::errc() || ptr != f.data() + e + 1 || !std::isfinite(v))
    fail("{}:{}: '{}' in columns {}-{} is not a number", path.string(), line_number, f, start + 1,
         start + width);
  return v;
}

int int_field(const std::string& line, std::size_t start, std::size_t width,
              const std::filesystem::path& path, int line_number) {
  const double v = field(line, start, width, path, line_number);
  if (v != std::floor(v) || std::fabs(v) > 1e6)
    fail("{}:{}: '{}' is not an integer", path.string(), line_number, line.substr(start, width));
  return static_cast<int>(v);
}

}  // namespace

Sp3 Sp3::read(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  Sp3 sp3;
  std::string line;
  int n = 0;
  double time_offset = 0.0;  // added to the file's epochs to get GPST
  bool header = true;
  bool have_eof = false;
  bool have_first = false;
  while (getline_capped(in, line, path.string(), n + 1)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!have_first) {
      if (line.find_first_not_of(' ') == std::string::npos) continue;  // leading blank lines
      have_first = true;
      if (line.size() < 3 || line[0] != '#' ||
          std::string("abcd").find(line[1]) == std::string::npos)
        fail("{}:{}: not an SP3 file (it must start with #a, #b, #c or #d)", path.string(), n);
      sp3.version_ = line[1];
      continue;
    }
    if (line.rfind("%c", 0) == 0 && header && line.size() >= 12) {
      const std::string system = line.substr(9, 3);
      if (system == "BDT")
        time_offset = kBdtToGpst;
      else if (system == "UTC" || system == "TAI")
        fail("{}:{}: SP3 time system {} is not supported (GPS, GAL, BDT are)", path.string(), n,
             system);
      header = false;  // only the first %c line names the time system
      continue;
    }
    if (line.rfind("EOF", 0) == 0) {
      have_eof = true;
      break;
    }
    if (line.rfind("* ", 0) == 0) {
      Calendar c;
      c.year = int_field(line, 3, 4, path, n);
      c.month = int_field(line, 8, 2, path, n);
      c.day = int_field(line, 11, 2, path, n);
      c.hour = int_field(line, 14, 2, path, n);
      c.minute = int_field(line, 17, 2, path, n);
      c.second = field(line, 20, 11, path, n);
      if (c.year < 1980 || c.year > 2200 || c.month < 1 || c.month > 12 || c.day < 1 ||
          c.day > 31 || c.hour > 23 || c.minute > 59 || c.second < 0 || c.second >= 61)
        fail("{}:{}: '{}' is not an epoch", path.string(), n, line);
      const GpsSeconds t = gps_from_calendar(c) + time_offset;
      if (!sp3.epochs_.empty() && t <= sp3.epochs_.back())
        fail("{}:{}: epochs go backwards or repeat", path.string(), n);
      sp3.epochs_.push_back(t);
      for (auto& [sat, track] : sp3.positions_)
        track.push_back(Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
      continue;
    }
    if (line.size() > 1 && line[0] == 'P') {
      if (sp3.epochs_.empty()) fail("{}:{}: a position before the first epoch", path.string(), n);
      std::string id = line.substr(1, 3);
      if (id[0] == ' ') id[0] = 'G';  // SP3-a/b: a blank system is GPS
      const auto sat = parse_sat_id(id);
      if (!sat) fail("{}:{}: '{}' is not a satellite", path.string(), n, line.substr(1, 3));
      const Vec3 km(field(line, 4, 14, path, n), field(line, 18, 14, path, n),
                    field(line, 32, 14, path, n));
      auto& track = sp3.positions_[*sat];
      if (track.size() < sp3.epochs_.size())
        track.resize(sp3.epochs_.size(), Vec3::Constant(std::numeric_limits<double>::quiet_NaN()));
      // 0, 0, 0 marks a missing position.
      if (km.squaredNorm() > 0.0) track.back() = km * 1e3;
    }
  }
  if (sp3.epochs_.empty()) fail("{}: no epoch records (truncated file?)", path.string());
  if (!have_eof) fail("{}:{}: the file ends without its EOF line (truncated?)", path.string(), n);
  sp3.index_runs();
  return sp3;
}

std::vector<SatId> Sp3::satellites() const {
  std::vector<SatId> sats;
  for (const auto& [sat, track] : positions_) sats.push_back(sat);
  return sats;
}

std::optional<Vec3> Sp3::at_epoch(const SatId& sat, std::size_t i) const {
  auto it = positions_.find(sat);
  if (it == positions_.end() || i >= it->second.size() || std::isnan(it->second[i].x()))
    return std::nullopt;
  return it->second[i];
}

void Sp3::index_runs() {
  const int count = static_cast<int>(epochs_.size());
  std::vector<double> steps;
  for (int i = 1; i < count; ++i) steps.push_back(epochs_[i] - epochs_[i - 1]);
  if (!steps.empty()) {
    std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2),
                     steps.end());
    interval_ = steps[steps.size() / 2];
  }
  run_first_.assign(static_cast<std::size_t>(count), 0);
  run_last_.assign(static_cast<std::size_t>(count), count - 1);
  for (int i = 1; i < count; ++i)
    run_first_[i] = epochs_[i] - epochs_[i - 1] > 1.5 * interval_ ? i : run_first_[i - 1];
  for (int i = count - 2; i >= 0; --i)
    run_last_[i] = epochs_[i + 1] - epochs_[i] > 1.5 * interval_ ? i : run_last_[i + 1];
}

std::optional<Vec3> Sp3::position(const SatId& sat, GpsSeconds t) const {
  auto it = positions_.find(sat);
  if (it == positions_.end() || epochs_.empty() || t < epochs_.front() || t > epochs_.back())
    return std::nullopt;
  const std::vector<Vec3>& track = it->second;
  const int count = static_cast<int>(epochs_.size());
  const int points = std::min(kLagrangePoints, count);
  const int after =
      static_cast<int>(std::upper_bound(epochs_.begin(), epochs_.end(), t) - epochs_.begin());
  // The run of evenly spaced epochs holding t: t at or after epoch `after - 1`, before `after`.
  const int at = std::max(after - 1, 0);
  if (after < count && run_first_[after] == after && t > epochs_[at]) return std::nullopt;  // gap
  const int run_first = run_first_[at], run_last = run_last_[at];
  if (run_last - run_first + 1 < points) return std::nullopt;
  // The window of `points` epochs centred on t, inside the run.
  const int first = std::clamp(after - points / 2, run_first, run_last - points + 1);
  Vec3 sum = Vec3::Zero();
  for (int j = first; j < first + points; ++j) {
    if (static_cast<std::size_t>(j) >= track.size() || std::isnan(track[j].x()))
      return std::nullopt;
    double weight = 1.0;
    for (int m = first; m < first + points; ++m)
      if (m != j) weight *= (t - epochs_[m]) / (epochs_[j] - epochs_[m]);
    sum += weight * track[j];
  }
  return sum;
}

}  // namespace umbra::gnss

#include "raster/points.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <optional>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::raster {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

WorldPoint parse_point(const std::string& text, const char* flag) {
  const auto fields = csv::split_line(text);
  if (fields.size() != 2)
    fail("{} '{}': expected X,Y (e.g. {} 147830.5,6398690)", flag, text, flag);
  const auto x = csv::to_number(fields[0]);
  const auto y = csv::to_number(fields[1]);
  if (!x || !y) fail("{} '{}': X and Y must be finite numbers", flag, text);
  return {"0", *x, *y};
}

std::vector<WorldPoint> read_points_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open the points file", path.string());
  std::string line;
  LineReader lines(in, path.string());
  if (!lines.next(line)) fail("{}: empty file; expected a header with columns x,y", path.string());
  const auto header = csv::split_line(line);
  int col_x = -1, col_y = -1, col_id = -1;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    const std::string name = lower(header[i]);
    if (name == "x")
      col_x = i;
    else if (name == "y")
      col_y = i;
    else if ((name == "id" || name == "name") && col_id < 0)
      col_id = i;
  }
  if (col_x < 0 || col_y < 0) fail("{}:1: header '{}' has no x and y columns", path.string(), line);
  std::vector<WorldPoint> points;
  int line_number = 1;
  while (lines.next(line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fields = csv::split_line(line);
    const int needed = std::max({col_x, col_y, col_id}) + 1;
    if (static_cast<int>(fields.size()) < needed)
      fail("{}:{}: {} fields, the header has {}", path.string(), line_number, fields.size(),
           header.size());
    const auto x = csv::to_number(fields[col_x]);
    const auto y = csv::to_number(fields[col_y]);
    if (!x || !y)
      fail("{}:{}: x '{}' or y '{}' is not a finite number", path.string(), line_number,
           fields[col_x], fields[col_y]);
    std::string id = col_id >= 0 ? fields[col_id] : std::to_string(points.size());
    points.push_back({std::move(id), *x, *y});
  }
  if (points.empty()) fail("{}: no points after the header", path.string());
  return points;
}

}  // namespace umbra::raster

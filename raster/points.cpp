#include "raster/points.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/error.hpp"

namespace umbra::raster {
namespace {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"')
      quoted = !quoted;
    else if (ch == ',' && !quoted) {
      fields.push_back(field);
      field.clear();
    } else if (ch != '\r')
      field.push_back(ch);
  }
  fields.push_back(field);
  for (auto& f : fields) {
    const auto first = f.find_first_not_of(" \t");
    const auto last = f.find_last_not_of(" \t");
    f = first == std::string::npos ? "" : f.substr(first, last - first + 1);
  }
  return fields;
}

std::optional<double> to_number(const std::string& text) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

}  // namespace

WorldPoint parse_point(const std::string& text) {
  const auto fields = split_csv_line(text);
  if (fields.size() != 2)
    fail("--point '{}': expected X,Y in the DSM's CRS (e.g. --point 147830.5,6398690)", text);
  const auto x = to_number(fields[0]);
  const auto y = to_number(fields[1]);
  if (!x || !y) fail("--point '{}': X and Y must be finite numbers", text);
  return {"0", *x, *y};
}

std::vector<WorldPoint> read_points_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open the points file", path.string());
  std::string line;
  if (!std::getline(in, line))
    fail("{}: empty file; expected a header with columns x,y", path.string());
  const auto header = split_csv_line(line);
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
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto fields = split_csv_line(line);
    const int needed = std::max({col_x, col_y, col_id}) + 1;
    if (static_cast<int>(fields.size()) < needed)
      fail("{}:{}: {} fields, the header has {}", path.string(), line_number, fields.size(),
           header.size());
    const auto x = to_number(fields[col_x]);
    const auto y = to_number(fields[col_y]);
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

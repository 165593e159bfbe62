#pragma once
// The one CSV line splitter every table reader uses (points, observation tables, trajectories,
// GnssLogger logs, smartLoc's `;`-separated exports): comma-separated unless told otherwise,
// double quotes protect separators, carriage returns dropped, fields trimmed of spaces and tabs;
// and strict number parsing of a field.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace umbra::csv {

std::vector<std::string> split_line(std::string_view line, char separator = ',');

// split_line for readers of many rows: the same fields, as views into the line (or, for a line
// with quotes or an interior carriage return, into the splitter's own copy), valid until the
// next split; no allocation per field once the splitter has seen a row.
class FieldSplitter {
 public:
  const std::vector<std::string_view>& split(std::string_view line);

 private:
  std::vector<std::string_view> views_;
  std::vector<std::string> owned_;
};
std::string trim(std::string_view text);
// The whole field as a finite number; nullopt otherwise (empty, trailing text, inf, nan).
std::optional<double> to_number(std::string_view text);

}  // namespace umbra::csv

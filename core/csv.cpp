#include "core/csv.hpp"

#include <charconv>
#include <cmath>

namespace umbra::csv {

std::string trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return "";
  const auto last = text.find_last_not_of(" \t\r");
  return std::string(text.substr(first, last - first + 1));
}

namespace {
std::string_view trim_view(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}
}  // namespace

const std::vector<std::string_view>& FieldSplitter::split(std::string_view line) {
  views_.clear();
  while (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find_first_of("\"\r") != std::string_view::npos) {
    owned_ = split_line(line);
    views_.assign(owned_.begin(), owned_.end());
    return views_;
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string_view::npos) {
      views_.push_back(trim_view(line.substr(start)));
      return views_;
    }
    views_.push_back(trim_view(line.substr(start, comma - start)));
    start = comma + 1;
  }
}

std::vector<std::string> split_line(std::string_view line, char separator) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"') {
      quoted = !quoted;
    } else if (ch == separator && !quoted) {
      fields.push_back(trim(field));
      field.clear();
    } else if (ch != '\r') {
      field.push_back(ch);
    }
  }
  fields.push_back(trim(field));
  return fields;
}

std::optional<double> to_number(std::string_view text) {
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

}  // namespace umbra::csv

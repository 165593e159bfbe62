#pragma once
// Range checks for numeric flags. CLI11's Range lets NaN through (every comparison with NaN is
// false) and accepts ±inf: these refuse both, and the message names the flag and the range,
// which --help shows too.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <string>

namespace umbra::cli {

// A finite number in [lo, hi]; `unit` goes into the help text ("deg", "m", "s").
inline CLI::Validator finite_in(double lo, double hi, const std::string& unit = "") {
  const std::string range = fmt::format("{:g} .. {:g}{}{}", lo, hi, unit.empty() ? "" : " ", unit);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        double value = 0;
        if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is not a number";
        if (!std::isfinite(value)) return "'" + text + "' is not a finite number";
        if (value < lo || value > hi) return "'" + text + "' is outside " + range;
        return {};
      },
      "in " + range);
}

}  // namespace umbra::cli

#pragma once
// Messages for the user go to stderr so that stdout stays clean for CSV/JSON.
#include <fmt/format.h>

#include <cstdio>

#include "core/printable.hpp"

namespace umbra::log {

void set_quiet(bool quiet);
bool quiet();

template <class... Args>
void info(fmt::format_string<Args...> format, Args&&... args) {
  if (quiet()) return;
  fmt::print(stderr, "umbra: {}\n", printable(fmt::format(format, std::forward<Args>(args)...)));
}

template <class... Args>
void warn(fmt::format_string<Args...> format, Args&&... args) {
  fmt::print(stderr, "umbra: warning: {}\n",
             printable(fmt::format(format, std::forward<Args>(args)...)));
}

}  // namespace umbra::log

#pragma once
// One error type for the whole library: a message a user can act on. Library code throws it;
// the CLI catches it once, prints the message on one line and exits non-zero.
#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace umbra {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

template <class... Args>
[[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) {
  throw Error(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace umbra

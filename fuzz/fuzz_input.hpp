#pragma once
// The parsers read files: each fuzz input is written to one temporary file per process and
// parsed from there. umbra::Error is the expected answer to bad input; anything else (a crash,
// a sanitizer report, another exception) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "core/error.hpp"

namespace umbra::fuzz {

inline const std::filesystem::path& input_path(const char* suffix) {
  static const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                            ("umbra_fuzz_" + std::to_string(::getpid()) + suffix);
  return path;
}

template <class Parse>
int run(const std::uint8_t* data, std::size_t size, const char* suffix, Parse&& parse) {
  const auto& path = input_path(suffix);
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  try {
    parse(path);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace umbra::fuzz

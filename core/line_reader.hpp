#pragma once
// The one way text inputs are read line by line: a line longer than the cap (1 MiB; /dev/zero
// or a binary file given as a table) is refused naming the file and line instead of buffering
// without end; a UTF-8 byte-order mark before the first line and a '\r' before each '\n' are
// dropped.
#include <cstdint>
#include <istream>
#include <string>

namespace umbra {

// std::getline with the cap of LineReader; `next_line` (1-based) names the line in the error.
bool getline_capped(std::istream& in, std::string& line, const std::string& path,
                    std::int64_t next_line);

class LineReader {
 public:
  static constexpr std::size_t kMaxLineBytes = 1 << 20;

  LineReader(std::istream& in, std::string path) : in_(in), path_(std::move(path)) {}

  // The next line without its end; false at the end of the input.
  bool next(std::string& line);
  // 1-based number of the line `next` returned last.
  std::int64_t line_number() const { return line_; }
  const std::string& path() const { return path_; }

 private:
  std::istream& in_;
  std::string path_;
  std::int64_t line_ = 0;
};

}  // namespace umbra

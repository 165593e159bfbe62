#include "core/line_reader.hpp"

#include "core/error.hpp"

namespace umbra {

bool getline_capped(std::istream& in, std::string& line, const std::string& path,
                    std::int64_t next_line) {
  line.clear();
  if (!in.good()) return false;
  // By chunks through istream::getline, which scans the stream's buffer for the newline at once
  // (a character at a time through the streambuf took most of a large table's read).
  char chunk[4096];
  bool any = false;
  for (;;) {
    in.getline(chunk, sizeof chunk);
    const auto got = static_cast<std::size_t>(in.gcount());
    any = any || got > 0;
    if (in.eof()) {  // the last line, without a newline (or nothing)
      line.append(chunk, got);
      if (any) in.clear(in.rdstate() & ~std::ios::failbit);
      break;
    }
    if (!in.fail()) {  // the newline was read: it counts in `got`, not in `chunk`
      line.append(chunk, got - 1);
      break;
    }
    line.append(chunk, got);  // a full chunk: the line goes on
    in.clear(in.rdstate() & ~std::ios::failbit);
    if (line.size() > LineReader::kMaxLineBytes)
      fail("{}:{}: a line longer than {} bytes: not a text table or log", path, next_line,
           LineReader::kMaxLineBytes);
  }
  if (line.size() > LineReader::kMaxLineBytes)
    fail("{}:{}: a line longer than {} bytes: not a text table or log", path, next_line,
         LineReader::kMaxLineBytes);
  return any;
}

bool LineReader::next(std::string& line) {
  if (!getline_capped(in_, line, path_, line_ + 1)) return false;
  ++line_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line_ == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);  // UTF-8 BOM
  return true;
}

}  // namespace umbra

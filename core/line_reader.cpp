#include "core/line_reader.hpp"

#include "core/error.hpp"

namespace umbra {

bool getline_capped(std::istream& in, std::string& line, const std::string& path,
                    std::int64_t next_line) {
  line.clear();
  std::streambuf* buffer = in.rdbuf();
  if (buffer == nullptr || !in.good()) return false;
  bool any = false;
  for (;;) {
    const int c = buffer->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      break;
    }
    any = true;
    if (c == '\n') break;
    line.push_back(static_cast<char>(c));
    if (line.size() > LineReader::kMaxLineBytes)
      fail("{}:{}: a line longer than {} bytes: not a text table or log", path, next_line,
           LineReader::kMaxLineBytes);
  }
  if (!any) in.setstate(std::ios::failbit);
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

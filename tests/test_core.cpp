// core/: the voxel view, the capped line reader, the CSV field splitter, printable messages, safe
// file names.
#include <gtest/gtest.h>

#include <numeric>
#include <sstream>
#include <vector>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "core/output_file.hpp"
#include "core/printable.hpp"
#include "core/voxel_view.hpp"

namespace umbra {
namespace {

TEST(VoxelView, DenseIndexingIsXFastestThenYThenZ) {
  std::vector<int> values(4 * 3 * 2);
  std::iota(values.begin(), values.end(), 0);
  const auto v = VoxelView<int>::dense(values.data(), 4, 3, 2);
  EXPECT_EQ(v(0, 0, 0), 0);
  EXPECT_EQ(v(1, 0, 0), 1);
  EXPECT_EQ(v(0, 1, 0), 4);
  EXPECT_EQ(v(0, 0, 1), 12);
  EXPECT_EQ(v({3, 2, 1}), 23);
  EXPECT_EQ(v.voxel_count(), 24);
  EXPECT_TRUE(v.contains(3, 2, 1));
  EXPECT_FALSE(v.contains(4, 0, 0));
  EXPECT_FALSE(v.contains(0, 0, -1));
  // A 2 x 2 x 2 sub-block at (1, 1, 0) through the parent's strides.
  const VoxelView<const int> sub{&v(1, 1, 0), 2, 2, 2, v.stride_y, v.stride_z};
  EXPECT_EQ(sub(1, 1, 1), v(2, 2, 1));
}

TEST(LineReader, DropsTheBomAndCarriageReturnsAndCapsLines) {
  std::istringstream in("\xEF\xBB\xBFx,y\r\n1,2\n\n3,4");
  LineReader lines(in, "t.csv");
  std::string line;
  std::vector<std::string> got;
  while (lines.next(line)) got.push_back(line);
  EXPECT_EQ(got, (std::vector<std::string>{"x,y", "1,2", "", "3,4"}));
  EXPECT_EQ(lines.line_number(), 4);
  std::istringstream endless(std::string(LineReader::kMaxLineBytes + 10, 'a'));
  LineReader capped(endless, "zero");
  EXPECT_THROW(capped.next(line), Error);
}

// Lines longer than the reader's 4 KiB chunks, a last line without a newline, and lines of
// exactly one chunk, against std::getline.
TEST(LineReader, LongLinesAcrossChunksEqualStdGetline) {
  std::string text;
  for (const std::size_t n : {0, 1, 4094, 4095, 4096, 4097, 9000, 3})
    text += std::string(n, static_cast<char>('a' + n % 26)) + "\n";
  text += "tail";
  for (const std::string& t : {text, text + "\n", std::string(8190, 'z')}) {
    std::istringstream a(t), b(t);
    std::string line, expected;
    std::vector<std::string> got, want;
    while (getline_capped(a, line, "t", 1)) got.push_back(line);
    while (std::getline(b, expected)) want.push_back(expected);
    EXPECT_EQ(got, want);
  }
}

TEST(CsvFieldSplitter, GivesSplitLinesFields) {
  csv::FieldSplitter splitter;
  for (const std::string line :
       {"a,b,c", " a , b ,c ", "", ",", "a,,b,", "x\r", "\"q,1\",2", "a\rb,c", "  ", "1.5,\"\""}) {
    const std::vector<std::string> want = csv::split_line(line);
    const std::vector<std::string_view>& got = splitter.split(line);
    ASSERT_EQ(got.size(), want.size()) << line;
    for (std::size_t i = 0; i < want.size(); ++i)
      EXPECT_EQ(got[i], want[i]) << line << " field " << i;
  }
}

TEST(Printable, EscapesC0C1AndDelButKeepsUtf8) {
  EXPECT_EQ(printable("a\x1b[31mb\x7f"), "a\\x1b[31mb\\x7f");
  EXPECT_EQ(printable("h\xc3\xb6he"), "h\xc3\xb6he");  // "höhe" stays
  EXPECT_EQ(printable("\xc2\x9b"), "\\xc2\\x9b");      // C1 CSI
}

TEST(SafeFileStem, NoSeparatorsNoDotDotNeverEmpty) {
  EXPECT_EQ(safe_file_stem("north/../x"), "north_.__x");
  EXPECT_EQ(safe_file_stem(".hidden"), "_hidden");
  EXPECT_EQ(safe_file_stem(""), "_");
  EXPECT_EQ(safe_file_stem("a b:c"), "a_b_c");
  EXPECT_EQ(safe_file_stem(std::string(300, 'x')).size(), 100u);
}

}  // namespace
}  // namespace umbra

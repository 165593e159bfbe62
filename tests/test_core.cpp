// core/: the voxel view, the capped line reader, printable messages, safe file names.
#include <gtest/gtest.h>

#include <numeric>
#include <sstream>
#include <vector>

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

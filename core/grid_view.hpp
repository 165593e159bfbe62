#pragma once
// A non-owning row-major 2D view: kernels see these, never GDAL or OpenCV types.
#include <cstddef>
#include <cstdint>

namespace umbra {

template <class T>
struct GridView {
  T* data = nullptr;
  std::int64_t width = 0;       // columns
  std::int64_t height = 0;      // rows; row 0 is north
  std::int64_t row_stride = 0;  // elements between the starts of two rows

  T& operator()(std::int64_t row, std::int64_t col) const { return data[row * row_stride + col]; }
  bool contains(std::int64_t row, std::int64_t col) const {
    return row >= 0 && col >= 0 && row < height && col < width;
  }
  std::int64_t cell_count() const { return width * height; }
  operator GridView<const T>() const { return {data, width, height, row_stride}; }
};

struct CellIndex {
  std::int64_t row = 0;
  std::int64_t col = 0;
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
};

}  // namespace umbra

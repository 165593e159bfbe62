#pragma once
// Raster<T>: an owned north-up grid with its georeferencing. Row 0 is north; the world point of
// cell (row, col) is its centre.
#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/grid_view.hpp"

namespace umbra::raster {

// GDAL's affine geotransform, restricted to north-up grids (no rotation terms).
struct GeoTransform {
  double origin_x = 0.0;       // west edge of column 0
  double cell_width_m = 1.0;   // > 0
  double origin_y = 0.0;       // north edge of row 0
  double cell_height_m = 1.0;  // > 0 (GDAL stores it negated)

  double col_centre_x(std::int64_t col) const { return origin_x + (col + 0.5) * cell_width_m; }
  double row_centre_y(std::int64_t row) const { return origin_y - (row + 0.5) * cell_height_m; }
  // Cell containing a world point (may lie outside the grid).
  CellIndex cell_at(double x, double y) const {
    return {static_cast<std::int64_t>(std::floor((origin_y - y) / cell_height_m)),
            static_cast<std::int64_t>(std::floor((x - origin_x) / cell_width_m))};
  }
  // The geotransform of a window starting at (row, col).
  GeoTransform window(std::int64_t row, std::int64_t col) const {
    return {origin_x + col * cell_width_m, cell_width_m, origin_y - row * cell_height_m,
            cell_height_m};
  }
  void to_gdal(double out[6]) const {
    out[0] = origin_x;
    out[1] = cell_width_m;
    out[2] = 0.0;
    out[3] = origin_y;
    out[4] = 0.0;
    out[5] = -cell_height_m;
  }
};

struct Georef {
  std::int64_t width = 0;
  std::int64_t height = 0;
  GeoTransform transform;
  std::string crs_wkt;  // empty: unknown CRS
};

template <class T>
struct Raster {
  Georef georef;
  std::optional<double> nodata;
  std::vector<T> data;  // row-major, width * height

  Raster() = default;
  Raster(Georef g, std::optional<double> nodata_value, T fill)
      : georef(std::move(g)),
        nodata(nodata_value),
        data(static_cast<std::size_t>(georef.width * georef.height), fill) {}

  std::int64_t width() const { return georef.width; }
  std::int64_t height() const { return georef.height; }
  T& at(std::int64_t row, std::int64_t col) { return data[row * georef.width + col]; }
  const T& at(std::int64_t row, std::int64_t col) const { return data[row * georef.width + col]; }
  GridView<T> view() { return {data.data(), georef.width, georef.height, georef.width}; }
  GridView<const T> view() const {
    return {data.data(), georef.width, georef.height, georef.width};
  }
};

}  // namespace umbra::raster

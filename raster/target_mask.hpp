#pragma once
// Which DSM cells bulk SEM computes: all of them, the non-zero cells of a mask raster on the
// DSM's grid, or the cells of any OGR layer (polygons: cell centres inside; lines such as road
// centrelines: cells the line touches), rasterised tile by tile so memory stays bounded.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <vector>

#include "raster/raster.hpp"

namespace umbra::raster {

class TargetMask {
 public:
  static TargetMask all();
  // A raster or a vector source, decided by what GDAL opens it as.
  static TargetMask open(const std::filesystem::path& path, const Georef& dsm);
  ~TargetMask();
  TargetMask(TargetMask&&) noexcept;
  TargetMask& operator=(TargetMask&&) noexcept;

  // 1 for every target cell of the window (row, col, width, height) of the DSM grid.
  std::vector<std::uint8_t> read(std::int64_t row, std::int64_t col, std::int64_t width,
                                 std::int64_t height) const;
  std::string describe() const;

 private:
  struct Impl;
  TargetMask();
  std::unique_ptr<Impl> impl_;
};

}  // namespace umbra::raster

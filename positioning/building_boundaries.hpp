#pragma once
// Building boundaries for shadow matching (seed 001, Section 3): the SEM of each candidate
// position, one byte per azimuth (elevation in 0.5° steps, rounded to nearest: error <= 0.25°),
// computed once per lattice cell by the SEM kernel (or read from a bulk SEM cube) and kept.
// The byte form is the tiles' form too, so matching from tiles gives the same answers.
#include <cstdint>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include "kernels/backend.hpp"
#include "kernels/sem_settings.hpp"
#include "raster/gdal_io.hpp"
#include "raster/points.hpp"
#include "raster/sem_cube.hpp"

namespace umbra::positioning {

inline constexpr double kBoundaryStepDeg = 0.5;  // one byte: 0..90° in 0.5° steps
std::uint8_t quantise_elevation(double elevation_deg);
inline double boundary_elevation_deg(std::uint8_t b) { return b * kBoundaryStepDeg; }

// A candidate lattice: x = x0 + i * spacing, y = y0 + j * spacing (x0, y0: the DSM's first cell
// centre, so a spacing equal to the cell size puts candidates on cell centres).
struct Lattice {
  double x0 = 0, y0 = 0, spacing = 1;
  double x(std::int64_t i) const { return x0 + static_cast<double>(i) * spacing; }
  double y(std::int64_t j) const { return y0 + static_cast<double>(j) * spacing; }
  static std::uint64_t key(std::int64_t i, std::int64_t j) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) |
           static_cast<std::uint32_t>(j);
  }
};

class BoundaryStore {
 public:
  // From the DSM through the SEM kernel; `cube` (optional) is a bulk SEM cube of the same grid
  // whose masks are read instead of computed.
  BoundaryStore(const raster::RasterSource& dsm, const kernels::SemSettings& settings,
                kernels::Backend& backend, const raster::RasterSource* cube = nullptr);
  int azimuth_count() const { return azimuths_; }
  const kernels::SemSettings& settings() const { return settings_; }
  // The boundaries of the lattice cells asked (computing the missing ones in one batch);
  // nullptr for a cell outside the DSM or on nodata. Pointers stay valid until the next call.
  std::vector<const std::uint8_t*> boundaries(
      const Lattice& lattice, std::span<const std::pair<std::int64_t, std::int64_t>> cells);
  std::size_t computed() const { return computed_; }

 private:
  const raster::RasterSource& dsm_;
  kernels::SemSettings settings_;
  kernels::Backend& backend_;
  const raster::RasterSource* cube_;
  std::optional<raster::SemCubeInfo> cube_info_;
  std::optional<raster::Raster<float>> cube_first_band_;  // where the cube has masks
  int azimuths_ = 360;
  std::unordered_map<std::uint64_t, std::vector<std::uint8_t>> masks_;  // empty vector: no mask
  std::size_t computed_ = 0;
};

}  // namespace umbra::positioning

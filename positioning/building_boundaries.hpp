#pragma once
// Building boundaries for shadow matching (seed 001, Section 3): the SEM of each candidate
// position, one byte per azimuth (elevation in 0.5° steps, rounded up: 0 <= error < 0.5°).
// A BoundarySource answers, per node of the candidate lattice, whether it is a candidate (on
// the map, not inside a building), its height and its boundary: from a DSM through the SEM
// kernel (DsmBoundaries, computed once per node and kept) or from packed map tiles
// (positioning/map_tiles.hpp), which hold the same bytes, so both give the same matches.
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "kernels/backend.hpp"
#include "kernels/sem_settings.hpp"
#include "raster/gdal_io.hpp"
#include "raster/points.hpp"
#include "raster/sem_cube.hpp"
#include "raster/sem_products.hpp"

namespace umbra::positioning {

// A boundary byte is the SEM cube's (raster/sem_products.hpp): 0.5° steps rounded up, so a
// satellite predicted visible clears the true mask; reading a cube or tiles gives the same bytes.
inline constexpr double kBoundaryStepDeg = raster::kCubeStepDeg;
inline std::uint8_t quantise_elevation(double elevation_deg) {
  return raster::quantise_mask(static_cast<float>(elevation_deg));
}
inline double boundary_elevation_deg(std::uint8_t b) { return raster::dequantise_mask(b); }

// The candidate lattice: x = x0 + i * spacing, y = y0 + j * spacing (x0, y0: the DSM's first
// cell centre, so a spacing equal to the cell size puts candidates on cell centres).
struct Lattice {
  double x0 = 0, y0 = 0, spacing = 1;
  double x(std::int64_t i) const { return x0 + static_cast<double>(i) * spacing; }
  double y(std::int64_t j) const { return y0 + static_cast<double>(j) * spacing; }
  // The nodes i0..i1 x j0..j1 (inclusive) inside the square of side `side_m` around (cx, cy).
  struct Range {
    std::int64_t i0 = 0, i1 = -1, j0 = 0, j1 = -1;
  };
  Range square(double cx, double cy, double side_m) const {
    const double h = side_m / 2;
    return {static_cast<std::int64_t>(std::ceil((cx - h - x0) / spacing)),
            static_cast<std::int64_t>(std::floor((cx + h - x0) / spacing)),
            static_cast<std::int64_t>(std::ceil((cy - h - y0) / spacing)),
            static_cast<std::int64_t>(std::floor((cy + h - y0) / spacing))};
  }
  static std::uint64_t key(std::int64_t i, std::int64_t j) {
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(i)) << 32) |
           static_cast<std::uint32_t>(j);
  }
};
Lattice dsm_lattice(const raster::Georef& dsm, double spacing_m);

struct CandidateCell {
  const std::uint8_t* boundary = nullptr;  // nullptr: not a candidate
  double z = 0;                            // antenna height in the map's height frame
};

class BoundarySource {
 public:
  virtual ~BoundarySource() = default;
  virtual const Lattice& lattice() const = 0;
  virtual int azimuth_count() const = 0;
  virtual double azimuth_step_deg() const = 0;
  virtual const std::string& crs_wkt() const = 0;
  // Pointers stay valid until the next call.
  virtual std::vector<CandidateCell> candidates(
      std::span<const std::pair<std::int64_t, std::int64_t>> cells) = 0;
  virtual std::size_t computed() const = 0;  // boundaries made (or read) so far
  double seconds = 0;                        // time spent making them
};

struct DsmCandidateRules {
  double spacing_m = 1.0;
  double building_height_m = 2.0;  // DSM - DTM above this: a building cell
  // Per DSM cell (row-major), 1 inside a building footprint: never a candidate. Empty: none.
  std::vector<std::uint8_t> inside_footprint;
};

class DsmBoundaries final : public BoundarySource {
 public:
  // `dsm_heights` is the DSM read whole; `dtm` (optional, same CRS) excludes building cells;
  // `cube` (optional) is a bulk SEM cube of the same grid whose masks are read, not computed.
  DsmBoundaries(const raster::RasterSource& dsm, const raster::Raster<float>& dsm_heights,
                const raster::Raster<float>* dtm, const kernels::SemSettings& settings,
                const DsmCandidateRules& rules, kernels::Backend& backend,
                const raster::RasterSource* cube = nullptr);
  const Lattice& lattice() const override { return lattice_; }
  int azimuth_count() const override { return azimuths_; }
  double azimuth_step_deg() const override { return settings_.azimuth_step_deg; }
  const std::string& crs_wkt() const override { return heights_.georef.crs_wkt; }
  std::vector<CandidateCell> candidates(
      std::span<const std::pair<std::int64_t, std::int64_t>> cells) override;
  std::size_t computed() const override { return computed_; }
  const kernels::SemSettings& settings() const { return settings_; }
  // The DSM height at a node when it may be a candidate (on the DSM, valid, not a building).
  std::optional<double> ground_if_open(std::int64_t i, std::int64_t j) const;

 private:
  const raster::RasterSource& dsm_;
  const raster::Raster<float>& heights_;
  const raster::Raster<float>* dtm_;
  kernels::SemSettings settings_;
  DsmCandidateRules rules_;
  kernels::Backend& backend_;
  const raster::RasterSource* cube_;
  std::optional<raster::SemCubeInfo> cube_info_;
  std::optional<raster::Raster<float>> cube_first_band_;  // where the cube has masks
  Lattice lattice_;
  int azimuths_ = 360;
  std::unordered_map<std::uint64_t, std::vector<std::uint8_t>> masks_;  // empty: no mask
  std::size_t computed_ = 0;
};

}  // namespace umbra::positioning

#pragma once
// Map tiles for real-time 3D-mapping-aided positioning (seed 001, Section 4): terrain heights on
// a 5 m grid as a 4-byte origin height plus 12-bit heights relative to it, and the building
// boundary of every outdoor candidate position (one byte per azimuth, the boundaries' 0.5°
// steps) in square tiles, each part compressed on its own (none, DEFLATE or Zstandard through
// GDAL's compressors). A query returns, for a search area, only the azimuths asked for.
//
// File (.umt): "UMBRATIL", u32 format (1), u32 header length, the header as JSON (CRS, grids,
// SEM settings, codec, and per tile its two parts' offsets and sizes), then the parts.
// Terrain part: f32 origin (the tile's lowest height), then per terrain cell (rows from north,
// columns from west) a 12-bit code, two codes in three bytes; height = origin + code * step,
// code 4095 = no data. Boundary part: a bitmap of the tile's lattice nodes (rows from north,
// bit k of byte k/8 = node k) marking the outdoor candidates, then azimuth by azimuth the bytes
// of those candidates in node order (azimuth-major: a query reads contiguous runs).
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kernels/backend.hpp"
#include "kernels/sem_settings.hpp"
#include "positioning/building_boundaries.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::positioning {

inline constexpr char kTileMagic[8] = {'U', 'M', 'B', 'R', 'A', 'T', 'I', 'L'};
inline constexpr std::uint32_t kTileFormat = 1;
inline constexpr std::uint16_t kTerrainNoData = 4095;

struct TileSettings {
  double tile_m = 100;               // side of a tile
  double terrain_cell_m = 5;         // terrain grid
  double terrain_step_m = 0.1;       // 12-bit code step: error <= step / 2, range 4094 * step
  std::string compression = "zstd";  // none, deflate, zstd
  void validate(double grid_m) const;
};

struct PackStats {
  std::size_t tiles = 0, positions = 0, terrain_cells = 0;
  // Bytes of every part, raw and under each codec (whatever the file uses).
  std::uint64_t terrain_raw = 0, terrain_deflate = 0, terrain_zstd = 0;
  std::uint64_t boundary_raw = 0, boundary_deflate = 0, boundary_zstd = 0;
  double area_km2 = 0;
  double max_terrain_error_m = 0;  // largest |decoded - mean of the DTM cells| seen
};

// Tiles covering the DSM. `dtm` gives the terrain and the building test (as shadowmatch).
PackStats pack_tiles(const std::filesystem::path& output, const raster::RasterSource& dsm,
                     const raster::Raster<float>& dsm_heights, const raster::Raster<float>& dtm,
                     const kernels::SemSettings& sem, const DsmCandidateRules& rules,
                     const TileSettings& tiles, kernels::Backend& backend);

bool is_tile_file(const std::filesystem::path& path);

class TileFile;

// Shadow matching from tiles: the same candidates and boundary bytes as DsmBoundaries with the
// settings the tiles were packed with; heights from the terrain tiles (+ antenna).
class TileBoundaries final : public BoundarySource {
 public:
  explicit TileBoundaries(const std::filesystem::path& path);
  ~TileBoundaries() override;
  const Lattice& lattice() const override;
  int azimuth_count() const override;
  double azimuth_step_deg() const override;
  const std::string& crs_wkt() const override;
  std::vector<CandidateCell> candidates(
      std::span<const std::pair<std::int64_t, std::int64_t>> cells) override;
  std::size_t computed() const override { return read_; }
  const TileFile& file() const { return *file_; }
  double grid_convergence_deg() const;  // the packed DSM's, at its centre

 private:
  std::unique_ptr<TileFile> file_;
  std::size_t read_ = 0;
};

struct TileQuery {
  double centre_x = 0, centre_y = 0, search_m = 100;
  std::vector<double> azimuths_deg;  // satellite azimuths (grid); each to its nearest mask azimuth
};

struct TileAnswer {
  std::vector<int> azimuth_index;                // distinct, in the order asked
  std::vector<double> x, y, ground_m;            // per candidate position in the area
  std::vector<std::vector<std::uint8_t>> bytes;  // per position, one per azimuth_index
  std::uint64_t raw_bytes = 0, deflate_bytes = 0, zstd_bytes = 0;  // the answer as bytes
};

TileAnswer query_tiles(const std::filesystem::path& path, const TileQuery& query);

// The terrain of every tile as one float GeoTIFF (NaN no data), and the boundaries as uint8
// bands on the lattice (255: not a candidate), the file's header as JSON.
void unpack_tiles(const std::filesystem::path& path, const std::filesystem::path& terrain_tif,
                  const std::filesystem::path& boundaries_tif);
std::string tile_header_json(const std::filesystem::path& path);

}  // namespace umbra::positioning

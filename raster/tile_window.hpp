#pragma once
// A tile of a grid and the window around it holding every cell within a halo of the tile,
// clipped to the grid: what a tile of bulk SEM reads so that its rays stay inside.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "core/log.hpp"
#include "kernels/sem_settings.hpp"
#include "raster/raster.hpp"

namespace umbra::raster {

// Cells of halo that contain every checkpoint within max_distance_m (the whole grid, `whole`,
// when the distance is infinite).
inline std::int64_t halo_cells(const GeoTransform& t, double max_distance_m, std::int64_t whole) {
  if (!std::isfinite(max_distance_m)) return whole;
  const double cells = std::ceil(max_distance_m / std::min(t.cell_width_m, t.cell_height_m));
  if (!(cells < static_cast<double>(whole))) return whole;  // no overflow for 1e300
  return std::min<std::int64_t>(whole, static_cast<std::int64_t>(cells) + 1);
}

// The grid's diagonal in metres: no ray is longer.
inline double grid_diagonal_m(const Georef& g) {
  return std::hypot(static_cast<double>(g.width) * g.transform.cell_width_m,
                    static_cast<double>(g.height) * g.transform.cell_height_m);
}

// A --max-distance beyond the grid's diagonal reaches the edge anyway: the same masks as an
// unlimited one, said in a note (and no overflow in the halo arithmetic).
inline kernels::SemSettings clamp_max_distance(kernels::SemSettings s, const Georef& g) {
  const double diagonal = grid_diagonal_m(g);
  if (std::isfinite(s.max_distance_m) && s.max_distance_m > diagonal) {
    log::info("--max-distance {:g} m is beyond the DSM's diagonal ({:.0f} m): rays run to the edge",
              s.max_distance_m, diagonal);
    s.max_distance_m = std::numeric_limits<double>::infinity();
  }
  return s;
}

// A rectangle of grid cells (a tile of a `umbra sem --plan`): rows [row, row + height), columns
// [col, col + width).
struct GridRegion {
  std::int64_t row = 0, col = 0, width = 0, height = 0;
};
inline GridRegion whole_grid(const Georef& g) { return {0, 0, g.width, g.height}; }
// The region's own grid: its size, the origin moved to its corner, the same CRS.
inline Georef region_georef(const Georef& g, const GridRegion& r) {
  return {r.width, r.height, g.transform.window(r.row, r.col), g.crs_wkt};
}

struct TileWindow {
  std::int64_t row = 0, col = 0, width = 0, height = 0;  // the tile
  std::int64_t window_row = 0, window_col = 0, window_width = 0, window_height = 0;

  // A tile cell (row, col relative to the tile) in window coordinates.
  CellIndex to_window(std::int64_t tile_row, std::int64_t tile_col) const {
    return {row + tile_row - window_row, col + tile_col - window_col};
  }
};

// The tile at (row, col), clipped to `region` (default the grid), and its window clipped to the
// grid: a region's tiles read the same windows as the whole grid's.
inline TileWindow tile_window(const Georef& g, std::int64_t row, std::int64_t col,
                              std::int64_t tile, std::int64_t halo,
                              std::optional<GridRegion> region = std::nullopt) {
  const GridRegion r = region ? *region : whole_grid(g);
  TileWindow w;
  w.row = row;
  w.col = col;
  w.height = std::min(tile, r.row + r.height - row);
  w.width = std::min(tile, r.col + r.width - col);
  w.window_row = std::max<std::int64_t>(0, row - halo);
  w.window_col = std::max<std::int64_t>(0, col - halo);
  w.window_height = std::min(g.height, row + w.height + halo) - w.window_row;
  w.window_width = std::min(g.width, col + w.width + halo) - w.window_col;
  return w;
}

}  // namespace umbra::raster

#include "positioning/building_boundaries.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_set>

#include "core/error.hpp"
#include "raster/sem_points.hpp"

namespace umbra::positioning {

std::uint8_t quantise_elevation(double elevation_deg) {
  const double steps = std::round(std::clamp(elevation_deg, 0.0, 90.0) / kBoundaryStepDeg);
  return static_cast<std::uint8_t>(steps);
}

BoundaryStore::BoundaryStore(const raster::RasterSource& dsm, const kernels::SemSettings& settings,
                             kernels::Backend& backend, const raster::RasterSource* cube)
    : dsm_(dsm), settings_(settings), backend_(backend), cube_(cube) {
  settings_.validate();
  if (cube_) {
    cube_info_ = raster::read_cube_info(*cube_);
    if (!cube_info_) fail("{}: not a SEM cube (no umbra SEM metadata)", cube_->path().string());
    const auto& g = cube_->georef();
    const auto& d = dsm_.georef();
    if (g.width != d.width || g.height != d.height ||
        std::abs(g.transform.origin_x - d.transform.origin_x) > 1e-6 ||
        std::abs(g.transform.origin_y - d.transform.origin_y) > 1e-6 ||
        std::abs(g.transform.cell_width_m - d.transform.cell_width_m) > 1e-9)
      fail("{}: the cube's grid is not the DSM's ({})", cube_->path().string(),
           dsm_.path().string());
    settings_ = cube_info_->settings;
  }
  azimuths_ = settings_.azimuth_count();
}

std::vector<const std::uint8_t*> BoundaryStore::boundaries(
    const Lattice& lattice, std::span<const std::pair<std::int64_t, std::int64_t>> cells) {
  std::vector<raster::WorldPoint> missing;
  std::vector<std::uint64_t> missing_keys;
  std::unordered_set<std::uint64_t> asked;
  for (const auto& [i, j] : cells) {
    const std::uint64_t key = Lattice::key(i, j);
    if (masks_.count(key) || !asked.insert(key).second) continue;
    missing.push_back({std::to_string(missing.size()), lattice.x(i), lattice.y(j)});
    missing_keys.push_back(key);
  }
  if (!missing.empty()) {
    std::vector<std::optional<raster::PointMask>> masks;
    if (cube_) {
      // The cube holds every cell; points outside it or on nodata have no mask.
      std::vector<raster::WorldPoint> inside;
      std::vector<std::size_t> where;
      const auto& g = cube_->georef();
      if (!cube_first_band_) cube_first_band_ = raster::cube_band_deg(*cube_, *cube_info_, 0.0);
      for (std::size_t k = 0; k < missing.size(); ++k) {
        const auto c = g.transform.cell_at(missing[k].x, missing[k].y);
        if (c.row >= 0 && c.col >= 0 && c.row < g.height && c.col < g.width &&
            std::isfinite(
                cube_first_band_->data[static_cast<std::size_t>(c.row * g.width + c.col)]))
          inside.push_back(missing[k]), where.push_back(k);
      }
      masks.assign(missing.size(), std::nullopt);
      auto read = raster::cube_masks_at(*cube_, *cube_info_, inside);
      for (std::size_t k = 0; k < read.size(); ++k) masks[where[k]] = std::move(read[k]);
    } else {
      masks = raster::sem_at_points_or_skip(dsm_, missing, settings_, backend_);
    }
    for (std::size_t k = 0; k < missing.size(); ++k) {
      std::vector<std::uint8_t> bytes;
      if (masks[k]) {
        bytes.reserve(masks[k]->elevation_deg.size());
        for (float e : masks[k]->elevation_deg) bytes.push_back(quantise_elevation(e));
      }
      masks_.emplace(missing_keys[k], std::move(bytes));
    }
    computed_ += missing.size();
  }
  std::vector<const std::uint8_t*> out;
  out.reserve(cells.size());
  for (const auto& [i, j] : cells) {
    const auto& m = masks_.at(Lattice::key(i, j));
    out.push_back(m.empty() ? nullptr : m.data());
  }
  return out;
}

}  // namespace umbra::positioning

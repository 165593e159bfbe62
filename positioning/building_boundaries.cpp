#include "positioning/building_boundaries.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <unordered_set>

#include "core/error.hpp"
#include "raster/sem_points.hpp"

namespace umbra::positioning {

Lattice dsm_lattice(const raster::Georef& dsm, double spacing_m) {
  return {dsm.transform.col_centre_x(0), dsm.transform.row_centre_y(0), spacing_m};
}

DsmBoundaries::DsmBoundaries(const raster::RasterSource& dsm,
                             const raster::Raster<float>& dsm_heights,
                             const raster::Raster<float>* dtm, const kernels::SemSettings& settings,
                             const DsmCandidateRules& rules, kernels::Backend& backend,
                             const raster::RasterSource* cube)
    : dsm_(dsm),
      heights_(dsm_heights),
      dtm_(dtm),
      settings_(settings),
      rules_(rules),
      backend_(backend),
      cube_(cube),
      lattice_(dsm_lattice(dsm_heights.georef, rules.spacing_m)) {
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

std::optional<double> DsmBoundaries::ground_if_open(std::int64_t i, std::int64_t j) const {
  const double x = lattice_.x(i), y = lattice_.y(j);
  const auto c = heights_.georef.transform.cell_at(x, y);
  if (c.row < 0 || c.col < 0 || c.row >= heights_.height() || c.col >= heights_.width())
    return std::nullopt;
  const auto cell = static_cast<std::size_t>(c.row * heights_.width() + c.col);
  const float z = heights_.data[cell];
  if (!std::isfinite(z)) return std::nullopt;
  if (!rules_.inside_footprint.empty() && rules_.inside_footprint[cell]) return std::nullopt;
  if (dtm_) {
    const auto d = dtm_->georef.transform.cell_at(x, y);
    if (d.row < 0 || d.col < 0 || d.row >= dtm_->height() || d.col >= dtm_->width())
      return std::nullopt;
    const float ground = dtm_->data[static_cast<std::size_t>(d.row * dtm_->width() + d.col)];
    if (!std::isfinite(ground) || z - ground > rules_.building_height_m) return std::nullopt;
  }
  return z;
}

std::vector<CandidateCell> DsmBoundaries::candidates(
    std::span<const std::pair<std::int64_t, std::int64_t>> cells) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<CandidateCell> out(cells.size());
  std::vector<std::pair<std::int64_t, std::int64_t>> open;
  std::vector<std::size_t> where;
  for (std::size_t k = 0; k < cells.size(); ++k)
    if (const auto z = ground_if_open(cells[k].first, cells[k].second)) {
      out[k].z = *z + settings_.observer_height_m;
      open.push_back(cells[k]);
      where.push_back(k);
    }
  const Lattice& lattice = lattice_;
  std::vector<raster::WorldPoint> missing;
  std::vector<std::uint64_t> missing_keys;
  std::unordered_set<std::uint64_t> asked;
  for (const auto& [i, j] : open) {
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
      std::vector<std::size_t> in_cube;
      const auto& g = cube_->georef();
      if (!cube_first_band_) cube_first_band_ = raster::cube_band_deg(*cube_, *cube_info_, 0.0);
      for (std::size_t k = 0; k < missing.size(); ++k) {
        const auto c = g.transform.cell_at(missing[k].x, missing[k].y);
        if (c.row >= 0 && c.col >= 0 && c.row < g.height && c.col < g.width &&
            std::isfinite(
                cube_first_band_->data[static_cast<std::size_t>(c.row * g.width + c.col)]))
          inside.push_back(missing[k]), in_cube.push_back(k);
      }
      masks.assign(missing.size(), std::nullopt);
      auto read = raster::cube_masks_at(*cube_, *cube_info_, inside);
      for (std::size_t k = 0; k < read.size(); ++k) masks[in_cube[k]] = std::move(read[k]);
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
  for (std::size_t n = 0; n < open.size(); ++n) {
    const auto& m = masks_.at(Lattice::key(open[n].first, open[n].second));
    if (!m.empty()) out[where[n]].boundary = m.data();
  }
  seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace umbra::positioning

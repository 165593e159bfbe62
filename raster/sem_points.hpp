#pragma once
// Surface elevation masks at individual points of a DSM (seed 003, Section 2).
#include <cstdint>
#include <optional>
#include <ostream>
#include <span>
#include <vector>

#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"
#include "raster/points.hpp"

namespace umbra::raster {

struct PointMask {
  WorldPoint point;
  CellIndex cell;                           // DSM cell holding the point
  double ground_m = 0.0;                    // DSM height there
  std::vector<float> elevation_deg;         // per azimuth
  std::vector<std::uint8_t> edge_reached;   // per azimuth: mask is a lower bound
  std::vector<std::uint32_t> nodata_cells;  // per azimuth: nodata checkpoints passed
  std::vector<float> horizon_distance_m;    // per azimuth: distance of the masking checkpoint
};

// Throws with the point's id when it lies outside the DSM or on a nodata cell.
std::vector<PointMask> sem_at_points(const RasterSource& dsm, std::span<const WorldPoint> points,
                                     const kernels::SemSettings& settings,
                                     kernels::Backend& backend);
// The same, with nullopt for the points outside the DSM or on nodata (read in the same window).
std::vector<std::optional<PointMask>> sem_at_points_or_skip(const RasterSource& dsm,
                                                            std::span<const WorldPoint> points,
                                                            const kernels::SemSettings& settings,
                                                            kernels::Backend& backend);

// CSV with header point,x,y,azimuth_deg,elevation_deg,edge_reached (one row per point and
// azimuth).
void write_masks_csv(std::ostream& out, std::span<const PointMask> masks,
                     const kernels::SemSettings& settings);
void write_masks_json(std::ostream& out, std::span<const PointMask> masks,
                      const kernels::SemSettings& settings, const std::string& dsm_name);

}  // namespace umbra::raster

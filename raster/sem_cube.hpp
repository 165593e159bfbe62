#pragma once
// Reading back a SEM cube written by bulk SEM (see docs/formats.md).
#include <optional>
#include <span>
#include <vector>

#include "raster/gdal_io.hpp"
#include "raster/sem_points.hpp"

namespace umbra::raster {

struct SemCubeInfo {
  kernels::SemSettings settings;  // step, max distance, observer height, method it was made with
  bool is_float = false;          // float32 degrees; else uint8 0.5° steps
};

// nullopt when the raster carries no umbra SEM metadata.
std::optional<SemCubeInfo> read_cube_info(const RasterSource& cube);

// One azimuth band, in degrees (uint8 cubes dequantised), nodata as NaN. Throws when the
// azimuth is not one of the cube's.
Raster<float> cube_band_deg(const RasterSource& cube, const SemCubeInfo& info, double azimuth_deg);

// The mask at each point, as sem_at_points would report it: the edge flags are recomputed from
// the grid geometry (they depend only on the position, azimuth and max distance).
std::vector<PointMask> cube_masks_at(const RasterSource& cube, const SemCubeInfo& info,
                                     std::span<const WorldPoint> points);

}  // namespace umbra::raster

#pragma once
// The Bayes-rule voxel baseline of `umbra heights --method voxel` (seed 000's Table 1 compares
// the signal-strength estimators with it): a noisy-or occupancy map of the observations over the
// footprints' box, read per footprint as `umbra voxel --footprint-heights` reads it (the median
// of the LOD1 column heights inside the footprint, voxel/footprint_heights.hpp).
#include <cstdint>
#include <span>
#include <vector>

#include "gnss/map_observations.hpp"
#include "kernels/backend.hpp"
#include "raster/footprint_geometry.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/footprint_heights.hpp"
#include "voxel/height_raster.hpp"
#include "voxel/sensor_model.hpp"

namespace umbra::voxel {

struct FootprintRoofSettings {
  double resolution_m = 1.0;
  double margin_m = 20.0;  // the box: the footprints' extent widened by this on every side
  // and from 5 m below the lowest receiver to this far above the highest (`--voxel-top`,
  // else `--max-rise`).
  double rise_m = 100.0;
  SensorModel sensor;
  UpdateSettings update;  // noisy-or, its defaults
  void validate() const;  // throws naming the flag
};

struct FootprintRoofs {
  std::vector<FootprintHeight> roofs;  // per footprint, elevations in the observations' frame
  HeightRaster heights;                // the map's LOD1 columns (voxel/height_raster.hpp)
  MapVolume volume;
  std::uint64_t rays = 0, voxels = 0;
  double seconds = 0;
};

// `obs` placed in the footprints' CRS; the footprints in the same plan frame.
FootprintRoofs footprint_roofs(const gnss::MapObservations& obs,
                               std::span<const raster::PlanPolygon> footprints,
                               const FootprintRoofSettings& settings, kernels::Backend& backend);

}  // namespace umbra::voxel

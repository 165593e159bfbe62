#pragma once
// Bulk SEM: every target cell of a DSM, processed in tiles with a halo of the max distance so
// that memory is bounded by the tile size (plus the halo), whatever the DSM size.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"
#include "raster/sem_batches.hpp"
#include "raster/target_mask.hpp"
#include "raster/tile_window.hpp"
#include "raster/visible_satellites.hpp"

namespace umbra::raster {

struct BulkOutputs {
  std::optional<std::filesystem::path> cube;  // A-band SEM cube
  bool float_cube = false;                    // float32 degrees instead of uint8 0.5° steps
  std::optional<std::filesystem::path> svf;
  std::optional<std::filesystem::path> vsf;
  std::optional<std::filesystem::path> mean_mask;
  std::optional<std::filesystem::path> open_sky;
  double open_sky_cutoff_deg = 15.0;
  // Mean visible-satellite count, GDOP and PDOP over `sky`'s epochs (3 bands).
  std::optional<std::filesystem::path> visible;
  SkyEpochs sky;
  Compression compression = Compression::deflate;
  std::uint64_t memory_budget = 0;  // working-memory bytes (--memory); 0: 3/4 of physical memory
  std::int64_t tile_size = 128;     // cells; a multiple of the cube's 128-cell GeoTIFF block keeps
                                    // writes whole
  // Only this part of the DSM, written as rasters of its size (a tile of a plan); its corner on
  // the tile_size grid gives the same values as the whole run's.
  std::optional<GridRegion> region;
};

// The iteration's counts and kernel time (nodata targets are written as nodata), and the
// consumer's time.
struct BulkSummary : SemIteration {
  double products_seconds = 0.0;  // quantisation and derived rasters
  double write_seconds = 0.0;     // waiting for GeoTIFF writes (they run beside the kernel)
};

// Refuses absurd settings and a plan that cannot fit the memory budget or the disk, before any
// pixel is read (run_bulk_sem calls it too).
void check_bulk_plan(const RasterSource& dsm, const kernels::SemSettings& settings,
                     const BulkOutputs& outputs);

BulkSummary run_bulk_sem(const RasterSource& dsm, const TargetMask& targets,
                         const kernels::SemSettings& settings, const BulkOutputs& outputs,
                         kernels::Backend& backend);

// Metadata keys of the cube (also read back by `umbra info` and `umbra convert`).
inline constexpr const char* kMetaAzimuthStep = "UMBRA_SEM_AZIMUTH_STEP_DEG";
inline constexpr const char* kMetaEncoding = "UMBRA_SEM_ENCODING";
inline constexpr const char* kMetaMaxDistance = "UMBRA_SEM_MAX_DISTANCE_M";
inline constexpr const char* kMetaObserverHeight = "UMBRA_SEM_OBSERVER_HEIGHT_M";
inline constexpr const char* kMetaMethod = "UMBRA_SEM_METHOD";
inline constexpr const char* kEncodingUint8 =
    "uint8: ceil(elevation / 0.5 deg), negative as 0, 255 nodata";
inline constexpr const char* kEncodingFloat = "float32: elevation in degrees, -9999 nodata";

}  // namespace umbra::raster

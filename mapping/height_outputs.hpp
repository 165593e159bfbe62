#pragma once
// What `umbra heights` writes: the per-footprint CSV, the footprints as GeoJSON with the first
// method's height, an LOD1 CityJSON (footprints extruded from their ground to the estimated
// roof), and every gradient peak. Each is written to a temporary file and renamed when done.
#include <filesystem>
#include <string>
#include <vector>

#include "mapping/building_heights.hpp"
#include "raster/building_footprints.hpp"

namespace umbra::mapping {

// Per footprint: the ground its height is measured from (NaN: unknown, heights are then roof
// elevations in the receivers' height frame).
struct HeightReport {
  const raster::BuildingSet& buildings;
  const std::vector<FootprintEstimate>& estimates;
  std::vector<double> ground_m;
  // roof - ground, or the roof where the ground is unknown (NaN stays NaN).
  double above_ground(std::size_t footprint, double roof_m) const;
  // The first method's first reading (what --geojson and --cityjson carry), or null.
  const HeightReading* first_reading(std::size_t footprint) const;
};

// id,method,height_m,low_m,high_m,signals,i8,iinf,roof_m,ground_m,reference_m
void write_heights_csv(std::ostream& out, const HeightReport& report);
// id,method,rank,height_m,strength_db_per_m,width_m (heights as in the CSV)
void write_peaks_csv(std::ostream& out, const HeightReport& report);
// `source` the footprints file: an OGR source's features are copied with their fields; a
// CityJSON's buildings get their outline, id and attributes. Adds height_m of the first method.
void write_heights_geojson(const std::filesystem::path& path, const std::filesystem::path& source,
                           const HeightReport& report);
// CityJSON 2.0, one LOD1 Solid per footprint with a height (ground, roof and wall semantics).
void write_lod1_cityjson(const std::filesystem::path& path, const HeightReport& report);

}  // namespace umbra::mapping

#pragma once
// Building footprints with heights from any OGR vector source (GeoPackage, GeoJSON, shapefile):
// their rings in the layer's CRS, and a DSM made by burning them onto a ground raster or a flat
// plane (LOD1: each footprint raised by its height above the ground under it).
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "raster/raster.hpp"

namespace umbra::raster {

struct FootprintFields {
  std::string height = "height";  // building height above the ground, m (empty: none read)
  std::string base;               // optional: ground elevation of the building, m
  double ground_m = 0.0;          // ground elevation when there is no base field
};

using Ring = std::vector<std::array<double, 2>>;

struct Footprint {
  std::string id;           // the feature's FID
  std::vector<Ring> rings;  // exterior and holes of every polygon part, closed or not
  double height_m = 0;
  double roof_m = 0;  // base (or ground) + height
};

struct FootprintSet {
  std::vector<Footprint> footprints;
  std::string crs_wkt;
};

// Polygons and multipolygons of the first layer; throws naming the file and the feature for a
// missing or non-numeric height, a non-polygon geometry or a geographic CRS.
FootprintSet read_footprints(const std::filesystem::path& path, const FootprintFields& fields);

// Copies every feature of the first layer of `input` (geometry and fields) to the GeoJSON
// `output`, adding the real fields `names` with values[feature][name] (NaN: null), features in
// the order read_footprints lists them.
void annotate_footprints(const std::filesystem::path& input, const std::filesystem::path& output,
                         const std::vector<std::string>& names,
                         const std::vector<std::vector<double>>& values);

// The grid of a footprint DSM: the ground raster's, or `cell_m` cells over the footprints'
// extent plus `margin_m`.
struct FootprintDsmGrid {
  std::optional<std::filesystem::path> ground;  // a DEM on which the buildings stand
  double cell_m = 1.0;
  double margin_m = 50.0;
};

// Writes a GeoTIFF DSM: the ground (or FootprintFields::ground_m) plus each footprint's height
// where the footprint covers a cell centre.
void write_footprint_dsm(const std::filesystem::path& footprints, const FootprintFields& fields,
                         const FootprintDsmGrid& grid, const std::filesystem::path& output);

}  // namespace umbra::raster

#pragma once
// Polygons with attributes written through OGR (GeoJSON or GeoPackage by the output's extension):
// the one writer of derived vector products such as road-side cuboids.
#include <filesystem>
#include <string>
#include <vector>

#include "raster/footprints.hpp"

namespace umbra::raster {

struct PolygonFeature {
  std::vector<Ring> rings;          // outer ring first (counter-clockwise), then holes
  std::vector<double> reals;        // one per PolygonLayer::real_fields; NaN: null
  std::vector<long long> integers;  // one per PolygonLayer::integer_fields
  std::vector<std::string> texts;   // one per PolygonLayer::text_fields
};

struct PolygonLayer {
  std::string name, crs_wkt;
  std::vector<std::string> text_fields, integer_fields, real_fields;
  std::vector<PolygonFeature> features;
};

// Written to a temporary file beside `path` and renamed when complete. The driver follows the
// extension: .geojson/.json GeoJSON, .gpkg GeoPackage (a shapefile is several files and
// cannot be renamed into place as one).
void write_polygon_layer(const std::filesystem::path& path, const PolygonLayer& layer);

}  // namespace umbra::raster

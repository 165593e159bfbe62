#pragma once
// Building footprints for height estimation, from any OGR vector source (GeoJSON, Shapefile,
// GeoPackage, SpatiaLite), from CityGML 2.0 (read here: GDAL's GML driver loses solids whose faces
// are xlinks) or from CityJSON 1.0/1.1/2.0, in one projected frame. A 2D polygon is the
// footprint as given; a 3D building (a CityGML or CityJSON solid or surface set) gives its ground
// surface (CityGML GroundSurface, CityJSON semantics "GroundSurface"),
// or else its lowest horizontal faces, or else its whole outline in plan, merged into one
// outline (so a triangulated floor has no inner walls).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "raster/footprints.hpp"
#include "raster/raster.hpp"

namespace umbra::raster {

struct Building {
  std::string id;
  std::vector<Ring> rings;          // in plan, in the set's frame; outer rings and holes
  double reference_height_m = NAN;  // a height attribute of the source (measuredHeight, ...)
  double ground_m = NAN;            // a 3D source's ground-surface height, in its height frame
  // A CityJSON object's scalar attributes or a CityGML building's simple properties, as text
  // (OGR sources keep their fields in the file).
  std::vector<std::pair<std::string, std::string>> attributes;
};

struct BuildingSet {
  std::vector<Building> buildings;
  std::string crs_wkt;    // the frame (projected, horizontal)
  bool from_ogr = false;  // features of the source's first OGR layer, in that order
  std::string id_field;   // the field or attribute the ids came from ("" : the feature id)
};

struct BuildingOptions {
  std::string id_field;  // empty: the first of id, gml_id, lokaalid, fid present
  std::string reference_field = "measuredHeight";  // "" : none
  std::string crs;  // the frame to reproject into; empty: the source's when projected, else
                    // the UTM zone of the buildings' centre
};

// Throws naming the file and the feature for an unreadable file, a feature without a polygon,
// a CityJSON with no buildings, a source without a CRS when --crs is not given.
BuildingSet read_buildings(const std::filesystem::path& path, const BuildingOptions& options);

// Per cell of `grid` (row-major): 1 where its centre is inside a building of `path`, read into
// the grid's CRS (shadow matching's and the tiles' "never a candidate" cells).
std::vector<std::uint8_t> inside_buildings_mask(const std::filesystem::path& path,
                                                const Georef& grid);

// The buildings as GeoJSON in their frame (one MultiPolygon each): id, their attributes as text
// and the real field `field` with values[building] (NaN: null). For sources OGR cannot copy
// feature by feature (CityJSON); OGR sources go through annotate_footprints, keeping every field.
void write_buildings_geojson(const std::filesystem::path& path, const BuildingSet& set,
                             const std::string& field, const std::vector<double>& values);

}  // namespace umbra::raster

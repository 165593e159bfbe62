#pragma once
// A road centre line from any OGR vector source (GeoJSON, Shapefile, GeoPackage): the one line
// feature of its first layer, as a polyline in a projected frame (the source's, --crs, or the
// UTM zone of a geographic source).
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace umbra::raster {

struct RoadLine {
  std::vector<std::array<double, 2>> points;  // x, y in the frame; consecutive repeats removed
  std::string crs_wkt;
};

// Throws naming the file for a layer without exactly one line feature (LineString, or a
// MultiLineString of one part), a line of fewer than two distinct points, no CRS without `crs`.
RoadLine read_road_line(const std::filesystem::path& path, const std::string& crs);
// A road given as points in `crs` (a projected CRS, "EPSG:n" or WKT; `flag` names it in errors).
RoadLine road_from_points(std::vector<std::array<double, 2>> points, const std::string& crs,
                          const std::string& flag);

}  // namespace umbra::raster

#pragma once
// Target points in world coordinates of the DSM's CRS.
#include <filesystem>
#include <string>
#include <vector>

namespace umbra::raster {

struct WorldPoint {
  std::string id;  // the CSV's id (or name) column, else the 0-based row number
  double x = 0.0;
  double y = 0.0;
};

// "X,Y" as typed on the command line after `flag`; throws naming it.
WorldPoint parse_point(const std::string& text, const char* flag = "--point");

// A CSV with a header naming columns x and y (any order, other columns ignored; an id or name
// column labels the points). Throws with the file and line of the first bad row.
std::vector<WorldPoint> read_points_csv(const std::filesystem::path& path);

}  // namespace umbra::raster

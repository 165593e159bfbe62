#include "raster/road_line.hpp"

#include <cmath>

#include "core/error.hpp"
#include "raster/vector_dataset.hpp"

namespace umbra::raster {

RoadLine read_road_line(const std::filesystem::path& path, const std::string& crs) {
  DatasetPtr ds = open_vector(path);
  OGRLayer& layer = *ds->GetLayer(0);
  RoadLine road;
  std::size_t lines = 0;
  layer.ResetReading();
  for (auto& feature : layer) {
    const OGRGeometry* g = feature->GetGeometryRef();
    if (g == nullptr) continue;
    const OGRLineString* line = nullptr;
    const auto type = wkbFlatten(g->getGeometryType());
    if (type == wkbLineString) {
      line = g->toLineString();
    } else if (type == wkbMultiLineString) {
      const OGRMultiLineString* multi = g->toMultiLineString();
      if (multi->getNumGeometries() != 1)
        fail("{}: feature {} is a MultiLineString of {} parts; give the road as one line",
             path.string(), feature->GetFID(), multi->getNumGeometries());
      line = multi->getGeometryRef(0);
    } else {
      continue;
    }
    if (++lines > 1)
      fail("{}: more than one line feature; give one road (its centre line) per file",
           path.string());
    for (int i = 0; i < line->getNumPoints(); ++i) {
      const std::array<double, 2> p{line->getX(i), line->getY(i)};
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]))
        fail("{}: vertex {} of the road is not a finite coordinate", path.string(), i);
      if (road.points.empty() || road.points.back() != p) road.points.push_back(p);
    }
  }
  if (lines == 0) fail("{}: no line feature (a road is a LineString)", path.string());
  if (road.points.size() < 2) fail("{}: the road line has fewer than two points", path.string());
  std::vector<std::array<double, 2>*> points;
  for (auto& p : road.points) points.push_back(&p);
  road.crs_wkt =
      place_points_in_frame(layer.GetSpatialRef(), crs, points, path, "the road's CRS with --crs");
  return road;
}

RoadLine road_from_points(std::vector<std::array<double, 2>> points, const std::string& crs,
                          const std::string& flag) {
  if (crs.empty()) fail("{}: points need a CRS (--crs)", flag);
  RoadLine road;
  road.points = std::move(points);
  road.crs_wkt = place_points_in_frame(nullptr, crs, {}, flag, "--crs");
  return road;
}

}  // namespace umbra::raster

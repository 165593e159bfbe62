#include <ogr_spatialref.h>

#include <cmath>
#include <limits>

#include "core/error.hpp"
#include "raster/vector_dataset.hpp"

namespace umbra::raster {

std::string place_points_in_frame(const OGRSpatialReference* source_in, const std::string& crs,
                                  const std::vector<std::array<double, 2>*>& points,
                                  const std::filesystem::path& path, const std::string& hint) {
  std::unique_ptr<OGRSpatialReference> source(source_in ? source_in->Clone() : nullptr);
  if (source && source->IsCompound()) source->StripVertical();
  OGRSpatialReference target;
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  if (!crs.empty()) {
    if (target.SetFromUserInput(crs.c_str()) != OGRERR_NONE)
      fail("--crs '{}': not a CRS GDAL knows", crs);
    if (target.IsCompound()) target.StripVertical();
    if (!target.IsProjected()) fail("--crs '{}': not a projected CRS (metres)", crs);
  } else if (!source) {
    fail("{}: the file names no CRS; give {}", path.string(), hint);
  } else if (source->IsProjected()) {
    target = *source;
  } else {
    double e[4] = {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()};
    for (const auto* p : points) {
      e[0] = std::min(e[0], (*p)[0]), e[1] = std::min(e[1], (*p)[1]);
      e[2] = std::max(e[2], (*p)[0]), e[3] = std::max(e[3], (*p)[1]);
    }
    const double lon = 0.5 * (e[0] + e[2]), lat = 0.5 * (e[1] + e[3]);
    target.SetWellKnownGeogCS("WGS84");
    target.SetUTM(static_cast<int>(std::floor((lon + 180.0) / 6.0)) + 1, lat >= 0);
  }
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  char* wkt = nullptr;
  target.exportToWkt(&wkt);
  const std::string frame = wkt;
  CPLFree(wkt);
  if (!source || source->IsSame(&target)) return frame;
  source->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> transform(
      OGRCreateCoordinateTransformation(source.get(), &target));
  if (!transform) fail("{}: cannot transform its CRS into the frame's", path.string());
  for (auto* p : points)
    if (!transform->Transform(1, &(*p)[0], &(*p)[1]))
      fail("{}: the vertex ({}, {}) does not transform into the frame", path.string(), (*p)[0],
           (*p)[1]);
  return frame;
}

}  // namespace umbra::raster

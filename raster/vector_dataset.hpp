#pragma once
// raster/'s own handle on OGR vector files (GDAL types stay inside raster/): an owning dataset
// pointer and the one way a footprint file is opened, with the one refusal.
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <array>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "raster/footprints.hpp"

namespace umbra::raster {

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

// The file's vector layers, or umbra::Error "PATH: not a vector layer GDAL/OGR can read".
DatasetPtr open_vector(const std::filesystem::path& path);

// The rings in plan (x, y) of the polygons in `g` (a polygon, a multipolygon or a collection;
// lines and points add nothing), appended to `rings`. A ring of fewer than four points (closed,
// so fewer than three corners) has no area and is left out.
void append_plan_rings(const OGRGeometry& g, std::vector<Ring>& rings);

// The one projected frame vector data is placed in: `crs` when given (refused unless projected),
// else the source's when projected, else the UTM zone of the points' centre. Reprojects
// `points` in place and returns the frame's WKT. Without a source CRS and without `crs`, fails
// "PATH: the file names no CRS; give HINT".
std::string place_points_in_frame(const OGRSpatialReference* source, const std::string& crs,
                                  const std::vector<std::array<double, 2>*>& points,
                                  const std::filesystem::path& path, const std::string& hint);

// A polygon from rings of points whose first two coordinates are x and y (outer ring first),
// each closed.
template <class Rings>
OGRPolygon ogr_polygon(const Rings& rings) {
  OGRPolygon polygon;
  for (const auto& r : rings) {
    OGRLinearRing ring;
    for (const auto& p : r) ring.addPoint(p[0], p[1]);
    ring.closeRings();
    polygon.addRing(&ring);
  }
  return polygon;
}

}  // namespace umbra::raster

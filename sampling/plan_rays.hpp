#pragma once
// Signal paths against a building footprint in plan (2D): where the horizontal projection of the
// path from a receiver towards a satellite first crosses into the footprint, and how far a
// receiver is from it. The 3D-mapping paper's "intersection height" is the height of the signal
// path at that crossing (the wall plane it would hit).
#include <optional>
#include <vector>

#include "raster/footprints.hpp"

namespace umbra::sampling {

struct PlanPolygon {
  std::vector<raster::Ring> rings;  // each closed (last point repeats the first)
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
};
PlanPolygon make_plan_polygon(const std::vector<raster::Ring>& rings);

enum class RayHitKind {
  miss,    // the path never passes over the footprint
  inside,  // the receiver stands inside it (no wall in front of it)
  enters,
};
struct RayHit {
  RayHitKind kind = RayHitKind::miss;
  double distance_m = 0;  // horizontal distance from the receiver to the crossing (enters only)
};

// The path from (x, y) towards azimuth (clockwise from the grid's north) given by its sine and
// cosine.
RayHit first_entry(const PlanPolygon& polygon, double x, double y, double sin_az, double cos_az);

bool contains(const PlanPolygon& polygon, double x, double y);
// Euclidean distance to the nearest point of the footprint (0 inside).
double distance_to(const PlanPolygon& polygon, double x, double y);

}  // namespace umbra::sampling

#pragma once
// Signal paths against a building footprint in plan (2D): where the horizontal projection of the
// path from a receiver towards a satellite first crosses into the footprint (which wall, how far
// along the footprint's perimeter, how far from the receiver), and how far a receiver is from
// it. The 3D-mapping paper's "intersection height" is the height of the signal path at that
// crossing; its composite images put the crossing's perimeter position on their x axis. Used by
// the sample-size metrics and the study; next by building heights and road-side cuboids.
#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "raster/footprints.hpp"

namespace umbra::raster {

struct PlanPolygon {
  std::vector<Ring> rings;  // each closed (last point repeats the first)
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
};
PlanPolygon make_plan_polygon(const std::vector<Ring>& rings);

// The box holding every polygon (infinite and inverted when there are none).
struct PlanBox {
  double xmin = INFINITY, ymin = INFINITY, xmax = -INFINITY, ymax = -INFINITY;
};
PlanBox extent_of(std::span<const PlanPolygon> polygons);

enum class RayHitKind {
  miss,    // the path never passes over the footprint
  inside,  // the receiver stands inside it (no wall in front of it)
  enters,
};
struct RayHit {
  RayHitKind kind = RayHitKind::miss;
  double distance_m = 0;  // horizontal distance from the receiver to the crossing (enters only)
  // The wall crossed (enters only): ring index (0 the outer ring, as given), edge index in the
  // ring (edge k runs from vertex k to k + 1), and the crossing's distance along the perimeter
  // from the first vertex of ring 0, running on over the rings in order (a courtyard's wall
  // comes after the outer ring's length): the composite image's x axis and the footprint
  // crossing kernel's, in metres.
  std::size_t ring = 0, wall = 0;
  double perimeter_m = 0;
};

// The path from (x, y) towards azimuth (clockwise from the grid's north) given by its sine and
// cosine.
RayHit first_entry(const PlanPolygon& polygon, double x, double y, double sin_az, double cos_az);

bool contains(const PlanPolygon& polygon, double x, double y);

// The signed area of a ring (counter-clockwise positive), m^2.
double signed_area(const Ring& ring);
// Flat rings (outer rings and holes in any order and orientation) as polygons: each outer ring
// counter-clockwise, open (no repeated first point), followed by the holes inside it, clockwise;
// a ring inside an odd number of others is a hole of the smallest of them.
std::vector<std::vector<Ring>> polygons_of(std::vector<Ring> rings);
// Euclidean distance to the nearest point of the footprint (0 inside).
double distance_to(const PlanPolygon& polygon, double x, double y);

}  // namespace umbra::raster

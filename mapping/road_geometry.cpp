#include "mapping/road_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/angles.hpp"
#include "core/error.hpp"

namespace umbra::mapping {

const char* road_side_name(RoadSide side) { return side == RoadSide::left ? "left" : "right"; }

Road::Road(const std::vector<PlanPoint>& points) {
  if (points.size() < 2) fail("a road needs at least two points");
  double chainage = 0;
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    RoadSegment seg;
    seg.start = points[i], seg.end = points[i + 1];
    const double dx = seg.end[0] - seg.start[0], dy = seg.end[1] - seg.start[1];
    seg.length_m = std::hypot(dx, dy);
    if (!(seg.length_m > 0)) fail("road points {} and {} coincide", i, i + 1);
    seg.chainage_m = chainage;
    seg.along = {dx / seg.length_m, dy / seg.length_m};
    seg.left = {-seg.along[1], seg.along[0]};
    double az = rad_to_deg(std::atan2(dx, dy));
    if (az < 0) az += 360.0;
    seg.azimuth_deg = az;
    chainage += seg.length_m;
    segments_.push_back(seg);
  }
}

double Road::length_m() const { return segments_.back().chainage_m + segments_.back().length_m; }

std::optional<RoadPlacement> Road::place(double x, double y) const {
  std::optional<RoadPlacement> best;
  double best_distance = std::numeric_limits<double>::infinity();
  bool best_beyond_end = false;
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    const RoadSegment& seg = segments_[i];
    const double px = x - seg.start[0], py = y - seg.start[1];
    const double t = px * seg.along[0] + py * seg.along[1];
    const double offset = px * seg.left[0] + py * seg.left[1];
    const double s = std::clamp(t, 0.0, seg.length_m);
    const double distance = std::hypot(t - s, offset);
    if (distance < best_distance) {
      best_distance = distance;
      best = RoadPlacement{i, s, offset};
      // A millimetre's grace: a receiver placed on an end point stays on the road after the
      // round trip through ECEF.
      best_beyond_end =
          (i == 0 && t < -1e-3) || (i + 1 == segments_.size() && t > seg.length_m + 1e-3);
    }
  }
  if (best_beyond_end) return std::nullopt;
  return best;
}

PlanPoint Road::point(std::size_t segment, double s_m, double offset_m) const {
  const RoadSegment& seg = segments_.at(segment);
  return {seg.start[0] + s_m * seg.along[0] + offset_m * seg.left[0],
          seg.start[1] + s_m * seg.along[1] + offset_m * seg.left[1]};
}

}  // namespace umbra::mapping

#pragma once
// A road for the road-side cuboid model (seed 002, Section 2.2): a centre line of straight
// segments in a projected frame, each with its direction, a left normal and its chainage, and the
// placement of a receiver on it (segment, position along, signed offset from the centre line).
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace umbra::mapping {

using PlanPoint = std::array<double, 2>;

enum class RoadSide : std::uint8_t { left, right };  // facing from the line's first point
const char* road_side_name(RoadSide side);

struct RoadSegment {
  PlanPoint start, end;
  double length_m = 0;
  double chainage_m = 0;   // distance along the road to `start`
  double azimuth_deg = 0;  // direction start -> end, clockwise from grid north, [0, 360)
  PlanPoint along, left;   // unit vectors: along the road, and to its left
};

struct RoadPlacement {
  std::size_t segment = 0;
  double s_m = 0;       // along the segment from its start, in [0, length]
  double offset_m = 0;  // from the centre line, positive to the left
};

class Road {
 public:
  // Consecutive points must differ; throws umbra::Error for fewer than two points.
  explicit Road(const std::vector<PlanPoint>& points);
  const std::vector<RoadSegment>& segments() const { return segments_; }
  double length_m() const;
  // The nearest segment's placement; nullopt beyond either end of the road.
  std::optional<RoadPlacement> place(double x, double y) const;
  // The plan point at `s_m` along segment `segment` and `offset_m` to its left.
  PlanPoint point(std::size_t segment, double s_m, double offset_m) const;

 private:
  std::vector<RoadSegment> segments_;
};

}  // namespace umbra::mapping

#pragma once
// Where and when the simulated receivers observe: static points over a time span, a walking loop
// of waypoints with pauses (the 3D-mapping paper's protocol: 1 Hz, about 20 s at each point), or
// receivers uniformly random in a box and in time.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "gnss/time.hpp"
#include "raster/gdal_io.hpp"
#include "raster/points.hpp"

namespace umbra::sim {

struct ReceiverEpoch {
  std::uint32_t receiver = 0;  // index into ReceiverPlan::names
  std::uint32_t step = 0;      // epoch number of this receiver (0, 1, ...)
  gnss::GpsSeconds time = 0;
  double x = 0, y = 0;  // DSM CRS
};

struct ReceiverPlan {
  std::vector<std::string> names;     // empty: receivers are named by their number
  std::vector<ReceiverEpoch> epochs;  // by time, then receiver
  double rate_s = 1.0;                // spacing of a receiver's epochs (0 for random receivers)
};

struct TimeSpan {
  gnss::GpsSeconds start = 0;
  gnss::GpsSeconds end = 0;  // inclusive for regular epochs
  double rate_s = 1.0;
};

struct Box {
  double xmin = 0, ymin = 0, xmax = 0, ymax = 0;
};
// "XMIN,YMIN,XMAX,YMAX"; throws naming `flag`.
Box parse_box(const std::string& text, const char* flag);

// Every point observes at start, start + rate, ... up to end.
ReceiverPlan static_receivers(std::span<const raster::WorldPoint> points, const TimeSpan& span);

// One walker starting at the first waypoint: pauses `pause_s` at each waypoint, walks to the next
// at `speed_mps` in a straight line, back to the first after the last, for the whole span.
ReceiverPlan walking_receiver(std::span<const raster::WorldPoint> waypoints, const TimeSpan& span,
                              double speed_mps, double pause_s);

// Where a random receiver may stand: on a valid DSM cell, and with a terrain model (--street,
// on the DSM's grid) only where the DSM is within 0.5 m of the terrain (streets and yards, not
// roofs).
class GroundFilter {
 public:
  GroundFilter(const raster::RasterSource& dsm, const raster::RasterSource* terrain);
  bool operator()(double x, double y) const;

 private:
  raster::Georef georef_;
  raster::Raster<float> heights_, terrain_;
};

// `count` receivers, each at one time uniform in [start, end) and one place uniform in the box;
// places where `accept` is false (off the DSM, nodata) are drawn again (up to 1000 times).
ReceiverPlan random_receivers(std::uint64_t count, const Box& box, const TimeSpan& span,
                              std::uint64_t seed,
                              const std::function<bool(double, double)>& accept);

}  // namespace umbra::sim

#pragma once
// Where every satellite is in the sky of one site over a time span: unit vectors (east, north,
// up) at nodes every `node_step_s`, linearly interpolated between them. One table serves every
// receiver of a DSM or a study area (GNSS ranges turn a direction by 0.03 deg over 10 km) and
// any number of random epochs, for the cost of one orbit evaluation per satellite and node.
#include <vector>

#include "gnss/geodesy.hpp"
#include "gnss/orbits.hpp"

namespace umbra::gnss {

struct SkyDirection {
  std::uint32_t satellite = 0;  // index into SkyTable::satellites()
  double az_deg = 0;            // clockwise from true north
  double el_deg = 0;
};

class SkyTable {
 public:
  // Nodes cover [start, end] (end included); satellites the orbits never cover are left out.
  SkyTable(const OrbitSource& orbits, const Vec3& site_ecef, GpsSeconds start, GpsSeconds end,
           double node_step_s);

  const std::vector<SatId>& satellites() const { return satellites_; }
  GpsSeconds start() const { return start_; }
  GpsSeconds end() const { return start_ + node_step_ * (nodes_ - 1); }
  // Satellites at or above `cutoff_deg` at time t (within [start, end]), by satellite index.
  // A satellite whose orbit is missing at either neighbouring node is left out.
  void directions_at(GpsSeconds t, double cutoff_deg, std::vector<SkyDirection>& out) const;

 private:
  std::vector<SatId> satellites_;
  GpsSeconds start_ = 0;
  double node_step_ = 1;
  std::size_t nodes_ = 0;
  // Per node, per satellite: ENU unit vector, NaN where the orbit does not cover the node.
  std::vector<Vec3> enu_;
};

}  // namespace umbra::gnss

#pragma once
// The constraints of the road-side cuboid model (seed 002, Section 2.3): a classified signal
// whose azimuth is within 45 deg of the cross-street direction (eq. 1) and whose elevation is at
// least 15 deg (eq. 2) reaches the facade plane of the side its satellite is on, W0/2 from the
// centre line, at along-road position s and height z = H0 + d tan(el) (d the horizontal
// distance to the facade along its azimuth). LOS says the building there is lower than z; NLOS
// or BS says it is at least z.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "gnss/map_observations.hpp"
#include "mapping/road_geometry.hpp"
#include "mapping/signal_classes.hpp"

namespace umbra::mapping {

enum class LateralPosition : std::uint8_t {
  reported,  // the receiver's offset from the centre line, clamped to the road
  centre     // every receiver on the centre line (the paper's drawing)
};

struct RoadsideParameters {
  double road_width_m = 0;          // W0, facade to facade (sidewalks included)
  double depth_m = 0;               // W1, the common depth of the cuboids
  double antenna_height_m = 0;      // H0, above the road
  double cell_m = 1.0;              // along-road grid
  double cross_street_deg = 45.0;   // eq. 1: at most this far from the cross-street direction
  double min_elevation_deg = 15.0;  // eq. 2
  double min_height_m = 3.0;        // lower: no building (Section 2.3)
  double merge_tolerance_m = 2.0;   // cells within this of a cuboid's mean height join it
  double off_road_m = 5.0;  // receivers farther than this outside the road edge are not on it
  // Elevations are raised by this before the height is taken: a receiver that tracks signals
  // diffracted up to this far below a roof edge (seed 000 after Bradbury 2007: 5 deg) sees the
  // LOS / blocked boundary that far below the roof. 0: the paper's rule as printed.
  double diffraction_allowance_deg = 0.0;
  LateralPosition lateral = LateralPosition::reported;
};

// Edge angles count as selected: exactly 45 deg from cross-street, exactly 15 deg elevation
// (a 1e-9 deg allowance absorbs the rounding of an azimuth computed from coordinates).
std::optional<RoadSide> select_signal(double grid_az_deg, double el_deg, double road_azimuth_deg,
                                      const RoadsideParameters& p);

struct FacadeHit {
  double s_m = 0;  // along the segment from its start
  double z_m = 0;  // above the road
};
// Where a signal from a receiver at `offset_m` left of the centre line and `s_m` along the
// segment reaches the facade plane of `side`.
FacadeHit facade_hit(double s_m, double offset_m, double grid_az_deg, double el_deg,
                     double road_azimuth_deg, RoadSide side, const RoadsideParameters& p);

struct Constraint {
  double z_m = 0;
  bool blocked = false;  // NLOS or BS: H >= z; LOS: H < z
};

// One side of one segment: cell k covers [k cell, (k+1) cell) along it (the last one ends at
// the segment's end).
struct SideGrid {
  std::size_t segment = 0;
  RoadSide side = RoadSide::left;
  double length_m = 0;
  std::vector<std::vector<Constraint>> cells;
};

struct ConstraintStats {
  std::size_t signals = 0, used = 0;
  std::size_t unclassified = 0, off_road = 0, along_road = 0, low_elevation = 0, beyond_segment = 0;
  std::size_t receivers_on_road = 0, receivers_off_road = 0;
};

struct ConstraintSet {
  std::vector<SideGrid> grids;  // per segment: left, then right
  ConstraintStats stats;
  std::vector<double> receiver_ground_m;  // z - H0 of each receiver on the road
};

ConstraintSet build_constraints(const gnss::MapObservations& observations,
                                std::span<const std::optional<SignalClass>> classes,
                                const Road& road, const RoadsideParameters& p);

}  // namespace umbra::mapping

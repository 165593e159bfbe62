#pragma once
// Heights from the road-side constraints (seed 002, Section 2.3): per cell the height that
// violates the fewest constraints, lowest among equals; below the minimum height no building;
// runs of building cells of similar height merged into cuboids.
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mapping/roadside_constraints.hpp"

namespace umbra::mapping {

struct CellHeight {
  double height_m = NAN;  // NaN: no constraint reached the cell; 0: no building
  std::uint32_t violations = 0, constraints = 0;
};

// Violations of height H: LOS constraints with z <= H plus blocked ones with z > H. The optimum
// is H = 0 or the z of a blocked constraint (the violations only change there); among equals the
// lowest. An optimum below `min_height_m` is reported as 0 with the violations of 0.
CellHeight solve_cell(std::span<const Constraint> constraints, double min_height_m);

std::uint32_t violations_at(std::span<const Constraint> constraints, double height_m);

struct SideProfile {
  std::size_t segment = 0;
  RoadSide side = RoadSide::left;
  double length_m = 0, cell_m = 1;
  std::vector<CellHeight> cells;
  double cell_start(std::size_t k) const { return static_cast<double>(k) * cell_m; }
  double cell_end(std::size_t k) const { return std::min(length_m, (k + 1) * cell_m); }
};

std::vector<SideProfile> solve_profiles(const ConstraintSet& set, const RoadsideParameters& p);

struct Cuboid {
  std::size_t segment = 0;
  RoadSide side = RoadSide::left;
  double s_start_m = 0, s_end_m = 0;  // along the segment
  double height_m = 0;                // the median of its cells' heights
  std::uint32_t cells = 0, violations = 0, constraints = 0;
};

// Consecutive building cells (height >= min_height) join the current cuboid while within
// `merge_tolerance_m` of its mean height; a cell without a building or without constraints ends
// it.
std::vector<Cuboid> merge_cuboids(std::span<const SideProfile> profiles,
                                  const RoadsideParameters& p);

struct RoadsideModel {
  std::vector<SideProfile> profiles;
  std::vector<Cuboid> cuboids;
  double ground_m = NAN;  // the road's height in the observations' height frame (cuboid bases)
  std::string crs_wkt;
};

// Profiles and cuboids of `set`; the ground is `ground_m` when finite, else the median of the
// receivers' heights less the antenna height.
RoadsideModel solve_roadside(const ConstraintSet& set, const RoadsideParameters& p,
                             const std::string& crs_wkt, double ground_m = NAN);

}  // namespace umbra::mapping

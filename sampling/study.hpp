#pragma once
// The sampling-efficiency simulation of the 3D-mapping paper (seed 000, Section 4.4): a square
// flat-roofed building on a plane, observers uniformly random in space and time in a square
// around it, the signal paths to every satellite above the cut-off, and which of them count
// towards the intersection metrics I_d. Pure geometry: no DSM, no signal model.
#include <array>
#include <cstdint>
#include <vector>

#include "gnss/sky_table.hpp"
#include "sampling/logistic.hpp"

namespace umbra::sampling {

struct StudySettings {
  std::uint64_t observer_epochs = 1'000'000;
  double building_side_m = 10;
  double building_height_m = 10;                       // the building of Table 3 and eq. 6
  std::vector<double> curve_heights_m{5, 10, 20, 40};  // Fig. 16's buildings
  double area_side_m = 100;       // observers in this square centred on the building
  double antenna_height_m = 1.5;  // above the plane: a handheld phone (simulate's default)
  double cutoff_deg = 0;
  double distance_bin_m = 2;
  std::uint64_t seed = 1;
  gnss::GpsSeconds start = 0, end = 0;  // observation times uniform in [start, end)
};

// The metrics whose share is reported; each is a vertical distance to the roof (inf: I_inf).
inline constexpr std::array<double, 4> kCurveDistances{1, 2, 8,
                                                       std::numeric_limits<double>::infinity()};

struct StudyResult {
  std::uint64_t observer_epochs = 0;
  std::uint64_t observations = 0;  // signal paths above the cut-off
  // Of the study building (building_height_m): observations counting towards I_d for
  // d in kIntersectionDistances (1, 2, 4, 8, 16, inf).
  std::array<std::uint64_t, 6> counts{};
  LogisticFit logit;  // contributes to I_inf ~ log(1 + distance)
  // Fig. 16: per distance bin, observations and, per curve height and kCurveDistances metric,
  // those contributing.
  std::vector<std::uint64_t> bin_observations;
  std::vector<std::vector<std::array<std::uint64_t, kCurveDistances.size()>>> bin_contributing;
  std::array<std::uint64_t, 90> elevation_histogram{};  // 1-degree bins, Fig. 15
};

StudyResult run_sampling_study(const gnss::SkyTable& sky, const StudySettings& settings);

}  // namespace umbra::sampling

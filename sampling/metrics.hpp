#pragma once
// Sample-size metrics of the 3D-mapping paper (seed 000, eqs. 3-4), with its vertical reading of
// "distance": an observation counts for a footprint when its signal path passes over the
// footprint, and towards I_d when the path's height where it crosses into the footprint is
// within d of the roof.
//   I_d(D, B) = number of observations of D with |intersection height - roof| <= d
//   W_n(D, B) = the smallest a with I_a(D, B) >= n (undefined while fewer than n intersect)
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "gnss/observations.hpp"
#include "raster/footprints.hpp"

namespace umbra::sampling {

inline constexpr std::array<double, 6> kIntersectionDistances{
    1, 2, 4, 8, 16, std::numeric_limits<double>::infinity()};
inline constexpr std::array<std::uint64_t, 4> kWindowCounts{1, 10, 100, 1000};

struct FootprintMetrics {
  std::string id;
  double height_m = 0, roof_m = 0;
  std::uint64_t receivers_inside = 0;  // observations made inside the footprint: not counted
  std::array<std::uint64_t, kIntersectionDistances.size()> intersections{};  // I_d
  std::array<std::optional<double>, kWindowCounts.size()> windows{};         // W_n, m
};

// I_d and W_n from the vertical distances |intersection height - roof| of the observations
// that pass over a footprint.
void fill_metrics(std::vector<double> vertical_distances, FootprintMetrics& m);

// The metrics of every footprint for an observation table. Receivers (ECEF) are placed in the
// footprints' CRS with their ellipsoidal height; roofs must be given in the same height frame
// (FootprintFields::base / ground_m). Missing (unreceived) rows count like received ones, as in
// the paper, which imputes them at 10 dB-Hz.
std::vector<FootprintMetrics> sampling_metrics(std::span<const gnss::Observation> observations,
                                               const raster::FootprintSet& footprints,
                                               const std::string& source);

// "I_1", "I_inf": the column and JSON key of I_d.
std::string metric_name(double d);
// The metrics CSV (docs/formats.md): footprint,height_m,roof_m,receivers_inside,I_...,W_...
void write_metrics_csv(std::ostream& out, const std::vector<FootprintMetrics>& metrics);

}  // namespace umbra::sampling

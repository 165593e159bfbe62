#pragma once
// Signals against footprints (the intersection step of seed 000, Section 3.1): every
// observation's horizontal path, through the footprint crossing kernel, gives the footprints it
// enters, nearest first; at each, the intersection height z_rx + d tan(el), the perimeter
// position and the C/N0 (a missing signal - predicted above the horizon, not received - imputed,
// 10 dB-Hz by default as the paper). Paths from receivers standing inside a footprint are
// dropped (the paper's filter: the receiver outside the building).
#include <cstdint>
#include <vector>

#include "gnss/map_observations.hpp"
#include "kernels/backend.hpp"
#include "raster/building_footprints.hpp"

namespace umbra::mapping {

struct SignalSettings {
  double impute_dbhz = 10.0;  // NaN: missing signals are dropped
  double min_elevation_deg = 0.0;
  double max_rise_m = 100.0;     // crossings higher than this above the receiver are not kept
  double height_offset_m = 0.0;  // subtracted from receiver heights (e.g. the geoid undulation)
  void validate() const;
};

struct Crossing {
  std::uint32_t footprint = 0;
  float height_m = 0, perimeter_m = 0;
};

struct FootprintSignals {
  // Per kept path (observations with a usable signal and a receiver outside every footprint):
  // its C/N0 and its crossings, nearest first.
  std::vector<float> cn0_dbhz;
  std::vector<std::uint32_t> observation;  // its row in the observation table
  std::vector<std::uint32_t> first;        // paths + 1 offsets into `crossings`
  std::vector<Crossing> crossings;
  std::vector<double> perimeter_length_m;   // per footprint
  std::uint64_t paths_inside = 0;           // dropped: receiver inside a footprint
  std::vector<std::uint32_t> inside_rows;   // their rows in the observation table
  std::uint64_t paths_beyond_capacity = 0;  // entering more footprints than the kernel keeps
  std::uint64_t missing_imputed = 0, unusable = 0;
  std::size_t paths() const { return cn0_dbhz.size(); }
};

FootprintSignals cross_footprints(const gnss::MapObservations& obs,
                                  const raster::BuildingSet& buildings,
                                  const SignalSettings& settings, kernels::Backend& backend);

}  // namespace umbra::mapping

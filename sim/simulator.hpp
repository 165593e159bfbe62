#pragma once
// The signal simulator: for every receiver epoch, every satellite above the cut-off is checked
// against the SEM of the receiver's DSM cell (one SEM per distinct cell, so static receivers,
// pauses and dense random receivers never re-march a ray), given a true propagation state and a
// C/N0 by the signal model, and the receiver's reported position gets its error.
#include <cstdint>
#include <functional>
#include <map>
#include <span>

#include "gnss/observations.hpp"
#include "gnss/sky_table.hpp"
#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"
#include "sim/receivers.hpp"
#include "sim/signal_model.hpp"

namespace umbra::sim {

struct SimulatedObservation {
  gnss::Observation obs;  // receiver: the reported position (ECEF)
  SignalState state = SignalState::los;
  gnss::Vec3 truth = gnss::Vec3::Zero();  // true antenna position (ECEF)
  float mask_deg = 0;                     // SEM at the satellite's azimuth
  std::uint32_t receiver = 0;
  // The sigma the reported position was drawn with (per horizontal axis; vertical): what a
  // receiver's own accuracy estimate would say, for `umbra voxel --position-samples`.
  float sigma_h_m = 0, sigma_v_m = 0;
};

struct SimulationSettings {
  kernels::SemSettings sem;  // observer_height_m is the antenna height above the DSM
  double cutoff_deg = 5.0;
  std::uint64_t seed = 1;
  SignalModel model;
};

struct SimulationStats {
  std::uint64_t epochs = 0, rows = 0, received = 0;
  std::map<SignalState, std::uint64_t> by_state;
  std::size_t sem_cells = 0;  // distinct DSM cells (one SEM each)
  double sem_seconds = 0, signal_seconds = 0;
};

// Runs the plan and hands the rows to `sink` in order (by epoch, then satellite), block by
// block; the output depends on the seed only, not on the thread count.
SimulationStats simulate(const raster::RasterSource& dsm, const gnss::SkyTable& sky,
                         const ReceiverPlan& plan, const SimulationSettings& settings,
                         kernels::Backend& backend,
                         const std::function<void(std::span<const SimulatedObservation>)>& sink);

// CSV: the observation table's columns (receiver = the reported position), then state,
// true_x,true_y,true_z (ECEF m), mask_deg and receiver (its name or number).
void write_simulated_csv_header(std::ostream& out);
void write_simulated_csv_rows(std::ostream& out, std::span<const SimulatedObservation> rows,
                              const ReceiverPlan& plan);

}  // namespace umbra::sim

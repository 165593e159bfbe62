#pragma once
// Shadow matching (seed 001, Section 3; scoring after Wang, Groves & Ziebart): candidate
// positions on a lattice inside a search square around the receiver's reported fix, each with
// its building boundary (SEM); per epoch every candidate is scored by how well the boundary's
// prediction (a satellite above it is directly visible) explains what was received. Static
// receivers accumulate the log-likelihood over epochs; moving ones run a grid filter (predict
// with a Gaussian random walk, update with the score).
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "gnss/map_observations.hpp"
#include "gnss/observation_csv.hpp"
#include "positioning/building_boundaries.hpp"
#include "raster/raster.hpp"

namespace umbra::positioning {

enum class ShadowScore { probabilistic, binary };
enum class ShadowEstimate { mean, argmax };
enum class ShadowMotion { automatic, stationary, moving };

struct ShadowSettings {
  double grid_m = 1.0;      // candidate spacing
  double search_m = 100.0;  // side of the square search area around the fix
  ShadowScore score = ShadowScore::probabilistic;
  ShadowEstimate estimate = ShadowEstimate::mean;
  ShadowMotion motion = ShadowMotion::automatic;
  int top = 10;  // candidates in the weighted mean
  // P(directly visible | C/N0): p_min at or below cn0_low, p_max at or above cn0_high, linear
  // between. A satellite above the cut-off that was not received has p_missing.
  double cn0_low_dbhz = 20, cn0_high_dbhz = 35;
  double p_min = 0.1, p_max = 0.9, p_missing = 0.05;
  // binary: received at or above this is "visible", everything else "blocked"; a match scores
  // log p_max, a mismatch log p_min.
  double binary_threshold_dbhz = 30;
  double cutoff_deg = 10;         // satellites below are left out
  double speed_mps = 2.0;         // moving: random-walk sigma per second of the predict step
  double static_radius_m = 15.0;  // automatic: fixes this close (RMS) to their median: static
  // The reported fix as evidence too: a Gaussian of this sigma around the first fix (static:
  // the prior) or around each epoch's fix (moving: one more measurement). 0: the fix only
  // centres the search.
  double fix_sigma_m = 10.0;
  // Static: successive epochs see almost the same sky, so their scores are not independent
  // evidence; each epoch counts min(1, dt / decorrelation) of its log-likelihood.
  double decorrelation_s = 10.0;
  std::optional<double> street_azimuth_deg;  // gives along_m / cross_m
  void validate() const;
};

struct TrackPoint {
  std::string receiver;
  gnss::GpsSeconds time = 0;
  double x = 0, y = 0, z = 0;   // the estimate (DSM CRS; z the DSM + antenna height)
  double score = 0;             // log-likelihood of the best candidate (accumulated when static)
  double fix_x = 0, fix_y = 0;  // the reported fix
  std::size_t candidates = 0, satellites = 0;
  bool stationary = false;
  double along_m = NAN, cross_m = NAN;  // estimate - fix along / across the street azimuth
};

// The final likelihood of the first receiver on its candidate lattice (one band per epoch
// with every_epoch for a static receiver), NaN outside the candidates.
struct LikelihoodRaster {
  raster::Georef georef;
  std::vector<std::vector<float>> bands;  // posterior probability per cell
};

// What of the first receiver's posterior to keep (building it costs a raster per epoch).
enum class LikelihoodKeep { none, last, every_epoch };

struct ShadowRun {
  std::vector<TrackPoint> track;
  std::optional<LikelihoodRaster> likelihood;
  double boundary_seconds = 0, scoring_seconds = 0;
  std::size_t boundaries = 0, epochs = 0;
};

// `obs` in the boundaries' CRS. Throws naming the receiver when a fix has no candidate near it.
ShadowRun shadow_match(const gnss::MapObservations& obs, const gnss::ReceiverColumn& receivers,
                       BoundarySource& boundaries, const ShadowSettings& settings,
                       LikelihoodKeep keep = LikelihoodKeep::none);

// log P(observation | candidate) summed over an epoch's satellites, for one boundary.
struct EpochSignal {
  double grid_az_deg = 0, el_deg = 0, cn0_dbhz = NAN;
  bool received = false;
};
double epoch_log_likelihood(const std::uint8_t* boundary, int azimuth_count, double step_deg,
                            std::span<const EpochSignal> signals, const ShadowSettings& s);

}  // namespace umbra::positioning

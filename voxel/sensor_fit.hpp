#pragma once
// Fitting the sensor model to labelled signals (`umbra voxel fit-sensor`): rows of an
// observation table with a truth label — the simulator's `state` column (los against
// diffracted / nlos / blocked) or a `los` column (1/0). The 4PL curve is fitted to the labels of
// the received signals by least squares (Levenberg-Marquardt, Eigen), as seed 000 fits its
// 4PL; the mixture's parameters are the classes' moments; the missing-signal likelihoods are
// the classes' shares of missing rows. The LOS curve (horizon / zenith C/N0) is the starting
// model's.
#include <filesystem>
#include <string>
#include <vector>

#include "gnss/orbits.hpp"
#include "voxel/sensor_model.hpp"

namespace umbra::voxel {

struct LabelledSignal {
  double el_deg = 0;
  double cn0_dbhz = 0;  // NaN when not received
  bool received = true;
  bool los = true;
};

// Rows with a label; throws naming the file for a table without a state or los column.
std::vector<LabelledSignal> read_labelled_signals(const std::filesystem::path& path);
// The received signals of a smartLoc raw export (gnss/smartloc.hpp) that carry an NLOS flag:
// elevations from the orbits at the ground truth, LOS = not NLOS; `left_out` counts the GNSS
// signals left out (flagged '#', or no orbit). SBAS rows are not read.
std::vector<LabelledSignal> read_smartloc_signals(const std::filesystem::path& path,
                                                  const gnss::OrbitSource& orbits,
                                                  std::uint64_t* left_out = nullptr);

struct ModelScore {
  std::uint64_t los_as_los = 0, los_as_blocked = 0, blocked_as_los = 0, blocked_as_blocked = 0;
  double accuracy() const;
};
// LOS iff the model's log ratio >= 0.
ModelScore score(const SensorModel& model, const std::vector<LabelledSignal>& signals);

struct SensorFit {
  SensorModel logistic, mixture;
  ModelScore logistic_score, mixture_score;
  std::uint64_t rows = 0, received = 0, los = 0;
  // Empirical P(LOS) of received signals per 2 dB bin of the C/N0 excess, beside the fit.
  struct Bin {
    double excess_db = 0;
    std::uint64_t count = 0;
    double empirical = 0, fitted = 0;
  };
  std::vector<Bin> bins;
};

SensorFit fit_sensor(const std::vector<LabelledSignal>& signals, const SensorModel& start);

}  // namespace umbra::voxel

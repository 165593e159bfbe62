#pragma once
// The GNSS sensor model of the voxel map: what a recorded signal (C/N0 at an elevation, or its
// absence) says about whether its ray is free. Each model gives the likelihood ratio
// r = P(z | ray free) / P(z | ray blocked); P(LOS | z) = r / (1 + r) with even prior odds.
// Every parameter lives in one JSON object (keys as the member names below, `umbra voxel
// --config`, `--print-config`); docs/voxel.md gives each default and its source.
#include <filesystem>
#include <string>

namespace umbra::voxel {

enum class SensorKind {
  logistic,  // P(LOS | z) as a four-parameter logistic (4PL) of the C/N0 excess (Lines & Basiri)
  mixture,   // Rician LOS amplitude, log-normal blocked C/N0 (Irish et al. 2014)
};

struct SensorModel {
  SensorKind kind = SensorKind::logistic;
  // The line-of-sight C/N0 expected at elevation el: horizon + (zenith - horizon) * sin(el);
  // the signal's excess x = C/N0 - that (the simulator's LOS curve, docs/simulate.md).
  double los_cn0_horizon_dbhz = 25.2;
  double los_cn0_zenith_dbhz = 39.7;
  // logistic: P(LOS | x) = lower + (upper - lower) / (1 + exp(-slope (x - midpoint)))
  // (seed 000, eq. 5); a signal predicted above the cut-off but not received: missing_p_los.
  double logistic_upper = 0.95;
  double logistic_lower = 0.05;
  double logistic_slope_per_db = 0.8;
  double logistic_midpoint_db = -5.0;
  double missing_p_los = 0.1;
  // mixture: LOS amplitude Rician with K factor rician_k_db around the LOS curve; blocked C/N0
  // normal in dB (log-normal power) blocked_loss_db below it with blocked_sigma_db; a missing
  // signal has P(missing | LOS) and P(missing | blocked) of its own. C/N0 is clamped to
  // [LOS - blocked_loss_db, LOS] before the densities are compared (their far tails cross).
  double rician_k_db = 12.0;
  double blocked_loss_db = 10.0;
  double blocked_sigma_db = 4.0;
  double missing_given_los = 0.02;
  double missing_given_blocked = 0.5;
  // Any one signal's log-likelihood ratio is kept within +-max_log_ratio (no single signal is
  // certain: a mislabelled one must not pin a voxel).
  double max_log_ratio = 6.0;

  // Throws umbra::Error naming `source` and the key for absurd values.
  void validate(const std::string& source) const;

  double los_cn0_dbhz(double el_deg) const;
  // log P(z | free) - log P(z | blocked) of a received signal, clamped to +-max_log_ratio.
  double log_ratio(double cn0_dbhz, double el_deg) const;
  // The same for a signal predicted above the cut-off that was not received.
  double missing_log_ratio() const;
  double p_los(double log_ratio) const;
};

// Defaults overlaid with the keys of a JSON file; an unknown key, a wrong type or an absurd
// value is an error naming the file and the key.
SensorModel read_sensor_model(const std::filesystem::path& path);
std::string sensor_model_json(const SensorModel& model);
const char* to_string(SensorKind kind);

}  // namespace umbra::voxel

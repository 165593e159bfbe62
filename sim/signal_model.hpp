#pragma once
// The simulator's signal model: what a receiver records for a satellite, given the elevation
// mask at the satellite's azimuth. Every parameter lives in one JSON object (keys as the member
// names below); docs/simulate.md gives each default and where it comes from.
#include <filesystem>
#include <string>

#include "core/counter_rng.hpp"

namespace umbra::sim {

// The true propagation state of a signal (the label the simulator writes).
enum class SignalState {
  los,         // the direct path clears the mask
  diffracted,  // at most diffraction_max_deg below the mask: a knife-edge loss on the direct path
  nlos,        // deeper, received only by a reflection
  blocked,     // deeper and no reflection reaches the receiver
};
const char* to_string(SignalState state);

struct SignalModel {
  // Line-of-sight C/N0 = horizon + (zenith - horizon) * sin(elevation), dB-Hz.
  double cn0_los_horizon_dbhz = 25.2;
  double cn0_los_zenith_dbhz = 39.7;
  // Knife-edge diffraction (ITU-R P.526) at the masking edge, L1 wavelength.
  double diffraction_max_deg = 5.0;  // deeper than this below the mask: not diffracted
  double wavelength_m = 0.19029367;  // GPS L1
  double edge_distance_m = 20.0;     // used when the SEM gives no masking distance
  // Reflected signals below the diffraction zone.
  double nlos_probability = 0.5;  // chance that a reflection reaches the receiver
  double nlos_loss_db = 10.0;     // reflection loss against the LOS C/N0
  double nlos_loss_sigma_db = 3.0;
  // Receiver.
  double cn0_floor_dbhz = 10.0;  // weaker signals are not reported (missing)
  double cn0_noise_sigma_db = 2.3;
  // Reported receiver position = truth + Gaussian error, per axis. The horizontal sigma widens
  // with the share of satellites that are not line of sight (urban canyons).
  double position_sigma_open_m = 2.5;
  double position_sigma_canyon_m = 2.5;
  double position_sigma_vertical_m = 0.0;
  double position_correlation_s = 0.0;  // Gauss-Markov time constant of the error; 0: white

  // Throws umbra::Error naming `source` and the key for absurd values.
  void validate(const std::string& source) const;
};

// Defaults overlaid with the keys of a JSON file; an unknown key, a wrong type or an absurd value
// is an error naming the file and the key.
SignalModel read_signal_model(const std::filesystem::path& path);
// The model as JSON (every key, for --print-config and the study's report).
std::string signal_model_json(const SignalModel& model);

// ITU-R P.526 knife-edge loss J(nu) in dB (0 for nu <= -0.78).
double knife_edge_loss_db(double nu);

struct SignalOutcome {
  SignalState state = SignalState::los;
  double cn0_dbhz = 0;  // NaN when the receiver reports nothing
};

// The draws of one signal, from the keyed generator (key: the row's indices).
struct SignalDraws {
  double nlos_uniform = 0;  // uniform [0, 1)
  double nlos_loss_normal = 0;
  double noise_normal = 0;
};

// What the receiver records for a satellite at `elevation_deg` behind a mask of `mask_deg`
// whose masking edge is `edge_distance_m` away (<= 0: the model's default).
SignalOutcome simulate_signal(const SignalModel& model, double elevation_deg, double mask_deg,
                              double edge_distance_m, const SignalDraws& draws);

}  // namespace umbra::sim

#pragma once
// The environmental-context HMM of seed 001, Section 5: three hidden states (indoor,
// intermediate, outdoor), two features per epoch (numSNR25, sumSNR25: the count and the summed
// C/N0 of the signals at or above 25 dB-Hz), Gaussian emissions, a first-order transition
// matrix and initial probabilities. The defaults are the paper's printed values.
#include <array>
#include <filesystem>
#include <string>

namespace umbra::positioning {

inline constexpr int kContextStates = 3;
enum class ContextState { indoor = 0, intermediate = 1, outdoor = 2 };
const char* context_state_name(ContextState s);

struct Gaussian {
  double mean = 0;
  double variance = 1;  // the paper's N(mu, sigma^2) gives the variance
};

struct ContextModel {
  double threshold_dbhz = 25.0;  // a signal counts when its C/N0 is at or above it
  // transition[i][j] = P(state j at epoch k+1 | state i at epoch k); rows sum to 1.
  std::array<std::array<double, kContextStates>, kContextStates> transition{
      {{2.0 / 3, 1.0 / 3, 0.0}, {1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.0, 1.0 / 3, 2.0 / 3}}};
  std::array<double, kContextStates> initial{0.25, 0.5, 0.25};
  std::array<Gaussian, kContextStates> num_snr25{{{4, 1.6}, {7.5, 1.36}, {9, 4}}};
  std::array<Gaussian, kContextStates> sum_snr25{{{50, 2500}, {150, 625}, {350, 5000}}};
};

// Throws umbra::Error naming `source` for a model that is not one: a probability outside
// [0, 1], a row or the initial vector not summing to 1 (within 1e-6), a variance <= 0.
void validate(const ContextModel& model, const std::string& source);

// The paper's model with the members a JSON file gives replaced (keys in docs/context.md):
// {"threshold_dbhz": 25, "transition": [[..3..], [..], [..]], "initial": [..3..],
//  "num_snr25": {"mean": [..3..], "variance": [..3..]}, "sum_snr25": {...}}.
// An unknown key, a wrong shape or an invalid model fails naming the file and the key.
ContextModel read_context_model(const std::filesystem::path& path);
std::string context_model_json(const ContextModel& model);  // the model in that form

}  // namespace umbra::positioning

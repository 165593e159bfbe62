#pragma once
// Inference in the context HMM over one epoch sequence: the Viterbi path (most likely state
// sequence) and the forward-backward posteriors P(state at k | all features of the sequence).
// Both run in log space, so emissions far in a Gaussian's tail (a modern receiver's 30 strong
// signals against the paper's outdoor mean of 9) neither underflow nor divide by zero.
#include <array>
#include <span>
#include <vector>

#include "positioning/context_model.hpp"

namespace umbra::positioning {

struct ContextFeatures {
  int num_snr25 = 0;       // signals at or above the threshold
  double sum_snr25 = 0.0;  // their summed C/N0, dB-Hz
};

struct ContextInference {
  std::vector<ContextState> viterbi;                          // per epoch
  std::vector<std::array<double, kContextStates>> posterior;  // per epoch, sums to 1
  double log_likelihood = 0.0;  // log P(features | model), natural log
};

// log P(features | state) for each state: the product of the two Gaussians.
std::array<double, kContextStates> context_log_emission(const ContextModel& model,
                                                        const ContextFeatures& features);

// An empty sequence gives an empty result. Viterbi ties go to the lower state index.
ContextInference infer_context(const ContextModel& model,
                               std::span<const ContextFeatures> sequence);

}  // namespace umbra::positioning

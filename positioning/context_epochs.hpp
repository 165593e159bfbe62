#pragma once
// The observation table turned into the context HMM's input: per receiver, its epochs in time
// order with numSNR25 and sumSNR25, cut into sequences where the receiver recorded nothing for
// longer than a gap (a log restarted, a receiver switched off).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "gnss/observation_csv.hpp"
#include "gnss/observations.hpp"
#include "positioning/context_hmm.hpp"

namespace umbra::positioning {

struct ContextEpoch {
  gnss::GpsSeconds time = 0;
  ContextFeatures features;
};

struct ContextSequence {
  std::string receiver;  // the table's receiver id, or "1" for a table without the column
  std::vector<ContextEpoch> epochs;
};

// Every epoch of the table counts, also one whose rows are all missing (nothing received: 0, 0).
// Only received rows with a C/N0 at or above `threshold_dbhz` are counted. `systems`, when not
// empty, keeps only those systems' signals (the paper used GPS and GLONASS). Sequences come in
// the receivers' first-seen order, each split where consecutive epochs are more than `max_gap_s`
// apart.
std::vector<ContextSequence> context_sequences(std::span<const gnss::Observation> table,
                                               const gnss::ReceiverColumn& receivers,
                                               double threshold_dbhz, double max_gap_s,
                                               const std::string& systems = "");

// The HMM over each sequence: `result[i]` belongs to `sequences[i]`.
std::vector<ContextInference> infer_sequences(const ContextModel& model,
                                              std::span<const ContextSequence> sequences);

}  // namespace umbra::positioning

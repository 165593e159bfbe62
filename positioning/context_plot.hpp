#pragma once
// The timeline of Fig. 18 (seed 001): per sequence, the forward-backward probability of each
// context over time, and the Viterbi state under it.
#include <filesystem>
#include <span>

#include "positioning/context_epochs.hpp"
#include "positioning/context_hmm.hpp"

namespace umbra::positioning {

// `inferences[i]` belongs to `sequences[i]`; at most `max_sequences` are drawn (the first ones).
void write_context_timeline_png(const std::filesystem::path& path,
                                std::span<const ContextSequence> sequences,
                                std::span<const ContextInference> inferences,
                                std::size_t max_sequences);

}  // namespace umbra::positioning

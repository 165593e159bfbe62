#include "positioning/context_plot.hpp"

#include <fmt/format.h>

#include <algorithm>

#include "sampling/charts.hpp"

namespace umbra::positioning {

void write_context_timeline_png(const std::filesystem::path& path,
                                std::span<const ContextSequence> sequences,
                                std::span<const ContextInference> inferences,
                                std::size_t max_sequences) {
  constexpr std::array<std::uint8_t, 3> kColour[kContextStates] = {
      {200, 40, 40}, {230, 160, 0}, {30, 110, 200}};  // indoor, intermediate, outdoor
  std::vector<sampling::Panel> panels;
  const std::size_t count = std::min({sequences.size(), inferences.size(), max_sequences});
  for (std::size_t q = 0; q < count; ++q) {
    const ContextSequence& seq = sequences[q];
    const ContextInference& inf = inferences[q];
    const double t0 = seq.epochs.front().time;
    const double span = std::max(1.0, seq.epochs.back().time - t0);
    sampling::Panel probabilities;
    probabilities.title = fmt::format("receiver {}: context probability", seq.receiver);
    probabilities.x_label = "time since the sequence start (s)";
    probabilities.y_label = "probability";
    probabilities.x_max = span;
    probabilities.y_min = 0, probabilities.y_max = 1;
    sampling::Panel states = probabilities;
    states.title = fmt::format("receiver {}: Viterbi context", seq.receiver);
    states.y_label = "0 indoor, 1 intermediate, 2 outdoor";
    states.y_min = -0.2, states.y_max = 2.2;
    sampling::Series viterbi{"Viterbi state", {}, {}, {0, 0, 0}};
    for (int s = 0; s < kContextStates; ++s) {
      sampling::Series p{context_state_name(static_cast<ContextState>(s)), {}, {}, kColour[s]};
      for (std::size_t k = 0; k < seq.epochs.size(); ++k) {
        p.x.push_back(seq.epochs[k].time - t0);
        p.y.push_back(inf.posterior[k][s]);
      }
      probabilities.series.push_back(std::move(p));
    }
    for (std::size_t k = 0; k < seq.epochs.size(); ++k) {
      viterbi.x.push_back(seq.epochs[k].time - t0);
      viterbi.y.push_back(static_cast<double>(inf.viterbi[k]));
    }
    states.series.push_back(std::move(viterbi));
    panels.push_back(std::move(probabilities));
    panels.push_back(std::move(states));
  }
  const std::string title =
      count < sequences.size()
          ? fmt::format("Environmental context (first {} of {} sequences)", count, sequences.size())
          : std::string("Environmental context");
  sampling::write_chart_png(path, title, panels, 2);
}

}  // namespace umbra::positioning

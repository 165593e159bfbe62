#include "positioning/context_epochs.hpp"

#include <map>
#include <utility>

#include "core/error.hpp"

namespace umbra::positioning {

std::vector<ContextSequence> context_sequences(std::span<const gnss::Observation> table,
                                               const gnss::ReceiverColumn& receivers,
                                               double threshold_dbhz, double max_gap_s,
                                               const std::string& systems) {
  if (!(max_gap_s > 0)) fail("--max-gap {} s: the gap must be > 0", max_gap_s);
  if (!receivers.empty() && receivers.index.size() != table.size())
    fail("the receiver column has {} rows, the table {}", receivers.index.size(), table.size());
  const std::size_t receiver_count = receivers.empty() ? 1 : receivers.names.size();
  // Per receiver, time -> features; std::map keeps each receiver's epochs in time order.
  std::vector<std::map<gnss::GpsSeconds, ContextFeatures>> per_receiver(receiver_count);
  for (std::size_t i = 0; i < table.size(); ++i) {
    const gnss::Observation& o = table[i];
    ContextFeatures& f = per_receiver[receivers.empty() ? 0 : receivers.index[i]][o.time];
    if (!systems.empty() && systems.find(static_cast<char>(o.sat.system)) == std::string::npos)
      continue;
    if (o.has_cn0() && o.cn0_dbhz >= threshold_dbhz) {
      ++f.num_snr25;
      f.sum_snr25 += o.cn0_dbhz;
    }
  }
  std::vector<ContextSequence> out;
  for (std::size_t r = 0; r < receiver_count; ++r) {
    const std::string name = receivers.empty() ? "1" : receivers.names[r];
    ContextSequence current{name, {}};
    for (const auto& [time, features] : per_receiver[r]) {
      if (!current.epochs.empty() && time - current.epochs.back().time > max_gap_s) {
        out.push_back(std::move(current));
        current = ContextSequence{name, {}};
      }
      current.epochs.push_back({time, features});
    }
    if (!current.epochs.empty()) out.push_back(std::move(current));
  }
  return out;
}

std::vector<ContextInference> infer_sequences(const ContextModel& model,
                                              std::span<const ContextSequence> sequences) {
  std::vector<ContextInference> out;
  out.reserve(sequences.size());
  std::vector<ContextFeatures> features;
  for (const ContextSequence& seq : sequences) {
    features.clear();
    for (const ContextEpoch& e : seq.epochs) features.push_back(e.features);
    out.push_back(infer_context(model, features));
  }
  return out;
}

}  // namespace umbra::positioning

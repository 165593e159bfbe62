#include "mapping/signal_classes.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>

#include "core/csv.hpp"
#include "core/error.hpp"

namespace umbra::mapping {

const char* signal_class_name(SignalClass c) {
  switch (c) {
    case SignalClass::los:
      return "los";
    case SignalClass::nlos:
      return "nlos";
    case SignalClass::blocked:
      return "bs";
  }
  return "?";
}

std::optional<SignalClass> signal_class_from_label(std::string_view label,
                                                   const std::string& where) {
  if (label.empty()) return std::nullopt;
  if (label == "los" || label == "diffracted") return SignalClass::los;
  if (label == "nlos") return SignalClass::nlos;
  if (label == "blocked" || label == "bs") return SignalClass::blocked;
  fail("{}: class '{}' is not los, diffracted, nlos, blocked or bs", where, label);
}

std::vector<std::optional<SignalClass>> classify_by_cn0(std::span<const gnss::Observation> rows,
                                                        double threshold_dbhz) {
  std::vector<std::optional<SignalClass>> out(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const gnss::Observation& o = rows[i];
    if (!o.received)
      out[i] = SignalClass::blocked;
    else if (std::isfinite(o.cn0_dbhz))
      out[i] = o.cn0_dbhz < threshold_dbhz ? SignalClass::nlos : SignalClass::los;
  }
  return out;
}

std::vector<std::optional<SignalClass>> classify_by_flag(std::span<const gnss::Observation> rows,
                                                         std::span<const std::string> flags,
                                                         const std::string& source) {
  std::vector<std::optional<SignalClass>> out(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].received) {
      out[i] = SignalClass::blocked;
      continue;
    }
    std::string f = csv::trim(flags[i]);
    for (char& c : f) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (f.empty()) continue;
    if (f == "1" || f == "true" || f == "yes" || f == "nlos")
      out[i] = SignalClass::nlos;
    else if (f == "0" || f == "false" || f == "no" || f == "los")
      out[i] = SignalClass::los;
    else
      fail("{}: data row {}: NLOS flag '{}' is not 1/0, true/false, yes/no or nlos/los", source,
           i + 1, flags[i]);
  }
  return out;
}

std::vector<std::optional<SignalClass>> classify_by_discriminator(
    std::span<const gnss::Observation> rows, std::span<const std::string> discriminator,
    std::span<const std::uint32_t> receivers, const DiscriminatorRule& rule,
    const std::string& source) {
  std::vector<std::optional<SignalClass>> out(rows.size());
  std::vector<double> value(rows.size(), NAN);
  // Rows of one receiver and satellite, in time order.
  std::map<std::tuple<std::uint32_t, gnss::SatId>, std::vector<std::size_t>> tracks;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].received) {
      out[i] = SignalClass::blocked;
      continue;
    }
    const std::string text = csv::trim(discriminator[i]);
    if (!text.empty()) {
      const auto v = csv::to_number(text);
      if (!v)
        fail("{}: data row {}: discriminator '{}' is not a number", source, i + 1,
             discriminator[i]);
      value[i] = *v;
    }
    tracks[{receivers.empty() ? 0u : receivers[i], rows[i].sat}].push_back(i);
  }
  for (auto& [key, track] : tracks) {
    std::stable_sort(track.begin(), track.end(),
                     [&](std::size_t a, std::size_t b) { return rows[a].time < rows[b].time; });
    const double t0 = rows[track.front()].time;
    std::size_t first = 0;
    while (first < track.size()) {
      const auto window = std::floor((rows[track[first]].time - t0) / rule.window_s);
      std::size_t last = first;
      int counter = 0;
      while (last < track.size() &&
             std::floor((rows[track[last]].time - t0) / rule.window_s) == window) {
        if (value[track[last]] < -rule.threshold_chips) ++counter;
        ++last;
      }
      const SignalClass c = counter > rule.count ? SignalClass::nlos : SignalClass::los;
      for (std::size_t k = first; k < last; ++k) out[track[k]] = c;
      first = last;
    }
  }
  return out;
}

}  // namespace umbra::mapping

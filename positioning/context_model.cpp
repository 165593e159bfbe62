#include "positioning/context_model.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace umbra::positioning {

const char* context_state_name(ContextState s) {
  switch (s) {
    case ContextState::indoor:
      return "indoor";
    case ContextState::intermediate:
      return "intermediate";
    case ContextState::outdoor:
      return "outdoor";
  }
  return "?";
}

namespace {

void check_distribution(const std::array<double, kContextStates>& p, const std::string& source,
                        const std::string& what) {
  double sum = 0;
  for (double v : p) {
    if (!(v >= 0 && v <= 1)) fail("{}: {} has {}, not a probability", source, what, v);
    sum += v;
  }
  if (std::abs(sum - 1) > 1e-6) fail("{}: {} sums to {}, not 1", source, what, sum);
}

void check_emissions(const std::array<Gaussian, kContextStates>& g, const std::string& source,
                     const std::string& what) {
  for (const Gaussian& e : g)
    if (!std::isfinite(e.mean) || !(e.variance > 0) || !std::isfinite(e.variance))
      fail("{}: {} needs finite means and variances > 0 (got N({}, {}))", source, what, e.mean,
           e.variance);
}

using Json = nlohmann::json;

std::array<double, kContextStates> three_numbers(const Json& j, const std::string& source,
                                                 const std::string& key) {
  if (!j.is_array() || j.size() != kContextStates)
    fail("{}: '{}' must be an array of {} numbers", source, key, kContextStates);
  std::array<double, kContextStates> out{};
  for (int i = 0; i < kContextStates; ++i) {
    if (!j[i].is_number()) fail("{}: '{}'[{}] is not a number", source, key, i);
    out[i] = j[i].get<double>();
  }
  return out;
}

void read_emissions(const Json& j, const std::string& source, const std::string& key,
                    std::array<Gaussian, kContextStates>& out) {
  if (!j.is_object()) fail("{}: '{}' must be an object with 'mean' and 'variance'", source, key);
  for (const auto& [member, value] : j.items()) {
    if (member != "mean" && member != "variance")
      fail("{}: unknown key '{}.{}' (mean, variance)", source, key, member);
    const auto v = three_numbers(value, source, key + "." + member);
    for (int i = 0; i < kContextStates; ++i)
      (member == "mean" ? out[i].mean : out[i].variance) = v[i];
  }
}

}  // namespace

void validate(const ContextModel& m, const std::string& source) {
  if (!std::isfinite(m.threshold_dbhz) || m.threshold_dbhz < 0 || m.threshold_dbhz > 70)
    fail("{}: threshold_dbhz {} is not a C/N0 in 0-70 dB-Hz", source, m.threshold_dbhz);
  const char* names[] = {"transition[0] (from indoor)", "transition[1] (from intermediate)",
                         "transition[2] (from outdoor)"};
  for (int i = 0; i < kContextStates; ++i) check_distribution(m.transition[i], source, names[i]);
  check_distribution(m.initial, source, "initial");
  check_emissions(m.num_snr25, source, "num_snr25");
  check_emissions(m.sum_snr25, source, "sum_snr25");
}

ContextModel read_context_model(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", source);
  Json j;
  try {
    j = Json::parse(in);
  } catch (const Json::parse_error& e) {
    fail("{}: not JSON ({})", source, e.what());
  }
  if (!j.is_object()) fail("{}: the context model must be a JSON object", source);
  ContextModel m;
  for (const auto& [key, value] : j.items()) {
    if (key == "threshold_dbhz") {
      if (!value.is_number()) fail("{}: 'threshold_dbhz' is not a number", source);
      m.threshold_dbhz = value.get<double>();
    } else if (key == "transition") {
      if (!value.is_array() || value.size() != kContextStates)
        fail("{}: 'transition' must be {} rows of {} numbers", source, kContextStates,
             kContextStates);
      for (int i = 0; i < kContextStates; ++i)
        m.transition[i] = three_numbers(value[i], source, "transition[" + std::to_string(i) + "]");
    } else if (key == "initial") {
      m.initial = three_numbers(value, source, key);
    } else if (key == "num_snr25") {
      read_emissions(value, source, key, m.num_snr25);
    } else if (key == "sum_snr25") {
      read_emissions(value, source, key, m.sum_snr25);
    } else {
      fail("{}: unknown key '{}' (threshold_dbhz, transition, initial, num_snr25, sum_snr25)",
           source, key);
    }
  }
  validate(m, source);
  return m;
}

std::string context_model_json(const ContextModel& m) {
  nlohmann::ordered_json j;
  j["threshold_dbhz"] = m.threshold_dbhz;
  j["transition"] = m.transition;
  j["initial"] = m.initial;
  for (const auto& [key, g] : {std::pair{"num_snr25", &m.num_snr25}, {"sum_snr25", &m.sum_snr25}}) {
    std::array<double, kContextStates> mean{}, variance{};
    for (int i = 0; i < kContextStates; ++i) mean[i] = (*g)[i].mean, variance[i] = (*g)[i].variance;
    j[key]["mean"] = mean;
    j[key]["variance"] = variance;
  }
  return j.dump(2);
}

}  // namespace umbra::positioning

#include "sim/signal_model.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "core/angles.hpp"
#include "core/error.hpp"

namespace umbra::sim {
namespace {

// Every key of the JSON object, bound to its member (one list: reading, writing, validation).
std::vector<std::pair<const char*, double SignalModel::*>> keys() {
  return {
      {"cn0_los_horizon_dbhz", &SignalModel::cn0_los_horizon_dbhz},
      {"cn0_los_zenith_dbhz", &SignalModel::cn0_los_zenith_dbhz},
      {"diffraction_max_deg", &SignalModel::diffraction_max_deg},
      {"wavelength_m", &SignalModel::wavelength_m},
      {"edge_distance_m", &SignalModel::edge_distance_m},
      {"nlos_probability", &SignalModel::nlos_probability},
      {"nlos_loss_db", &SignalModel::nlos_loss_db},
      {"nlos_loss_sigma_db", &SignalModel::nlos_loss_sigma_db},
      {"cn0_floor_dbhz", &SignalModel::cn0_floor_dbhz},
      {"cn0_noise_sigma_db", &SignalModel::cn0_noise_sigma_db},
      {"position_sigma_open_m", &SignalModel::position_sigma_open_m},
      {"position_sigma_canyon_m", &SignalModel::position_sigma_canyon_m},
      {"position_sigma_vertical_m", &SignalModel::position_sigma_vertical_m},
      {"position_correlation_s", &SignalModel::position_correlation_s},
  };
}

void require(bool ok, const std::string& source, const char* key, double value, const char* rule) {
  if (!ok) fail("{}: {} = {} must be {}", source, key, value, rule);
}

}  // namespace

const char* to_string(SignalState state) {
  switch (state) {
    case SignalState::los:
      return "los";
    case SignalState::diffracted:
      return "diffracted";
    case SignalState::nlos:
      return "nlos";
    default:
      return "blocked";
  }
}

void SignalModel::validate(const std::string& source) const {
  for (const auto& [key, member] : keys())
    require(std::isfinite(this->*member), source, key, this->*member, "a finite number");
  const auto non_negative = [&](const char* key, double v) {
    require(v >= 0, source, key, v, ">= 0");
  };
  for (const auto& [key, member] : std::vector<std::pair<const char*, double>>{
           {"diffraction_max_deg", diffraction_max_deg},
           {"nlos_loss_sigma_db", nlos_loss_sigma_db},
           {"cn0_noise_sigma_db", cn0_noise_sigma_db},
           {"position_sigma_open_m", position_sigma_open_m},
           {"position_sigma_canyon_m", position_sigma_canyon_m},
           {"position_sigma_vertical_m", position_sigma_vertical_m},
           {"position_correlation_s", position_correlation_s}})
    non_negative(key, member);
  require(nlos_probability >= 0 && nlos_probability <= 1, source, "nlos_probability",
          nlos_probability, "within [0, 1]");
  require(wavelength_m > 0 && wavelength_m < 10, source, "wavelength_m", wavelength_m,
          "in (0, 10) m");
  require(edge_distance_m > 0, source, "edge_distance_m", edge_distance_m, "> 0");
  require(diffraction_max_deg <= 90, source, "diffraction_max_deg", diffraction_max_deg, "<= 90");
  require(cn0_los_zenith_dbhz >= cn0_los_horizon_dbhz, source, "cn0_los_zenith_dbhz",
          cn0_los_zenith_dbhz, ">= cn0_los_horizon_dbhz");
  require(cn0_los_zenith_dbhz < 100, source, "cn0_los_zenith_dbhz", cn0_los_zenith_dbhz,
          "< 100 dB-Hz");
}

SignalModel read_signal_model(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open the signal-model config", path.string());
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    fail("{}: not valid JSON (byte {}): {}", path.string(), e.byte, e.what());
  } catch (const nlohmann::json::exception& e) {  // out_of_range: a number such as 1e999
    fail("{}: {} (numbers must be finite)", path.string(), e.what());
  }
  if (!doc.is_object()) fail("{}: the signal-model config must be a JSON object", path.string());
  SignalModel model;
  const auto known = keys();
  for (const auto& [key, value] : doc.items()) {
    const auto it =
        std::find_if(known.begin(), known.end(), [&](const auto& k) { return key == k.first; });
    if (it == known.end())
      fail("{}: unknown key \"{}\" (docs/simulate.md lists the keys)", path.string(), key);
    if (!value.is_number()) fail("{}: \"{}\" must be a number", path.string(), key);
    model.*(it->second) = value.get<double>();
  }
  model.validate(path.string());
  return model;
}

std::string signal_model_json(const SignalModel& model) {
  nlohmann::ordered_json doc;
  for (const auto& [key, member] : keys()) doc[key] = model.*member;
  return doc.dump(2);
}

double knife_edge_loss_db(double nu) {
  if (nu <= -0.78) return 0.0;
  const double v = nu - 0.1;
  return 6.9 + 20.0 * std::log10(std::sqrt(v * v + 1.0) + v);
}

SignalOutcome simulate_signal(const SignalModel& m, double elevation_deg, double mask_deg,
                              double edge_distance_m, const SignalDraws& draws) {
  const double los_cn0 =
      m.cn0_los_horizon_dbhz + (m.cn0_los_zenith_dbhz - m.cn0_los_horizon_dbhz) *
                                   std::sin(deg_to_rad(std::max(elevation_deg, 0.0)));
  const double below_deg = mask_deg - elevation_deg;  // > 0: the direct path is obstructed
  const double d = edge_distance_m > 0 ? edge_distance_m : m.edge_distance_m;
  SignalOutcome out;
  double cn0 = los_cn0;
  if (below_deg <= m.diffraction_max_deg) {
    out.state = below_deg < 0 ? SignalState::los : SignalState::diffracted;
    // Fresnel-Kirchhoff parameter of an edge at distance d for a plane wave: the edge's height
    // over the direct path (d tan theta) in units of sqrt(lambda d / 2). Just above the edge
    // (within the first Fresnel zone) a LOS signal loses up to 6 dB as well.
    const double nu = d * std::tan(deg_to_rad(below_deg)) * std::sqrt(2.0 / (m.wavelength_m * d));
    cn0 -= knife_edge_loss_db(nu);
  } else if (draws.nlos_uniform < m.nlos_probability) {
    out.state = SignalState::nlos;
    cn0 -= m.nlos_loss_db + m.nlos_loss_sigma_db * draws.nlos_loss_normal;
  } else {
    out.state = SignalState::blocked;
    out.cn0_dbhz = NAN;
    return out;
  }
  cn0 += m.cn0_noise_sigma_db * draws.noise_normal;
  out.cn0_dbhz = cn0 >= m.cn0_floor_dbhz ? cn0 : NAN;
  return out;
}

}  // namespace umbra::sim

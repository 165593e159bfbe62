#include "voxel/sensor_model.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <utility>
#include <vector>

#include "core/error.hpp"

namespace umbra::voxel {
namespace {

using Member = double SensorModel::*;
const std::vector<std::pair<const char*, Member>>& keys() {
  static const std::vector<std::pair<const char*, Member>> k = {
      {"los_cn0_horizon_dbhz", &SensorModel::los_cn0_horizon_dbhz},
      {"los_cn0_zenith_dbhz", &SensorModel::los_cn0_zenith_dbhz},
      {"logistic_upper", &SensorModel::logistic_upper},
      {"logistic_lower", &SensorModel::logistic_lower},
      {"logistic_slope_per_db", &SensorModel::logistic_slope_per_db},
      {"logistic_midpoint_db", &SensorModel::logistic_midpoint_db},
      {"missing_p_los", &SensorModel::missing_p_los},
      {"rician_k_db", &SensorModel::rician_k_db},
      {"blocked_loss_db", &SensorModel::blocked_loss_db},
      {"blocked_sigma_db", &SensorModel::blocked_sigma_db},
      {"missing_given_los", &SensorModel::missing_given_los},
      {"missing_given_blocked", &SensorModel::missing_given_blocked},
      {"max_log_ratio", &SensorModel::max_log_ratio},
  };
  return k;
}

double logit(double p) { return std::log(p / (1.0 - p)); }

// log of the modified Bessel function I0, without overflow for large arguments.
double log_bessel_i0(double z) {
  if (z < 50.0) return std::log(std::cyl_bessel_i(0.0, z));
  return z - 0.5 * std::log(2.0 * std::numbers::pi * z) + std::log1p(1.0 / (8.0 * z));
}

// Density of a C/N0 of x dB-Hz when the amplitude 10^(x/20) is Rician around the LOS
// amplitude 10^(mu/20) with factor K (power of the direct path over the scattered power).
double log_rician_db(double x, double mu, double k_db) {
  const double k = std::pow(10.0, k_db / 10.0);
  const double a = std::pow(10.0, (x - mu) / 20.0);  // amplitude relative to the LOS one: nu = 1
  const double sigma2 = 1.0 / (2.0 * k);
  const double log_pdf_a =
      std::log(a / sigma2) - (a * a + 1.0) / (2.0 * sigma2) + log_bessel_i0(a / sigma2);
  return log_pdf_a + std::log(a * std::numbers::ln10 / 20.0);  // dA/dx
}

double log_normal_db(double x, double mu, double sigma) {
  const double z = (x - mu) / sigma;
  return -0.5 * z * z - std::log(sigma * std::sqrt(2.0 * std::numbers::pi));
}

}  // namespace

const char* to_string(SensorKind kind) {
  return kind == SensorKind::logistic ? "logistic" : "mixture";
}

void SensorModel::validate(const std::string& source) const {
  const auto check = [&](bool ok, const char* key, const char* why) {
    if (!ok) fail("{}: \"{}\" {}", source, key, why);
  };
  for (const auto& [key, member] : keys())
    check(std::isfinite(this->*member), key, "must be a finite number");
  check(los_cn0_horizon_dbhz > 0 && los_cn0_horizon_dbhz < 70, "los_cn0_horizon_dbhz",
        "must be in (0, 70) dB-Hz");
  check(los_cn0_zenith_dbhz >= los_cn0_horizon_dbhz && los_cn0_zenith_dbhz < 70,
        "los_cn0_zenith_dbhz", "must be at least los_cn0_horizon_dbhz and below 70 dB-Hz");
  check(logistic_lower > 0 && logistic_lower < logistic_upper && logistic_upper < 1,
        "logistic_lower", "and logistic_upper must satisfy 0 < lower < upper < 1");
  check(logistic_slope_per_db > 0 && logistic_slope_per_db <= 20, "logistic_slope_per_db",
        "must be in (0, 20] per dB (a positive slope: stronger signals are more likely LOS)");
  check(std::fabs(logistic_midpoint_db) <= 40, "logistic_midpoint_db", "must be within +-40 dB");
  check(missing_p_los > 0 && missing_p_los < 1, "missing_p_los", "must be in (0, 1)");
  check(rician_k_db >= -10 && rician_k_db <= 30, "rician_k_db", "must be in [-10, 30] dB");
  check(blocked_loss_db >= 0 && blocked_loss_db <= 40, "blocked_loss_db", "must be in [0, 40] dB");
  check(blocked_sigma_db > 0.1 && blocked_sigma_db <= 20, "blocked_sigma_db",
        "must be in (0.1, 20] dB");
  check(missing_given_los > 0 && missing_given_los < 1, "missing_given_los", "must be in (0, 1)");
  check(missing_given_blocked > 0 && missing_given_blocked < 1, "missing_given_blocked",
        "must be in (0, 1)");
  check(max_log_ratio > 0 && max_log_ratio <= 12, "max_log_ratio", "must be in (0, 12]");
}

double SensorModel::los_cn0_dbhz(double el_deg) const {
  return los_cn0_horizon_dbhz +
         (los_cn0_zenith_dbhz - los_cn0_horizon_dbhz) * std::sin(el_deg * std::numbers::pi / 180.0);
}

double SensorModel::log_ratio(double cn0_dbhz, double el_deg) const {
  double r;
  if (kind == SensorKind::logistic) {
    const double x = cn0_dbhz - los_cn0_dbhz(el_deg);
    const double p =
        logistic_lower + (logistic_upper - logistic_lower) /
                             (1.0 + std::exp(-logistic_slope_per_db * (x - logistic_midpoint_db)));
    r = logit(p);
  } else {
    // A signal stronger than the LOS curve is as LOS-like as one on it, and one weaker than the
    // blocked mean as blocked-like as one at it: the two densities' far tails (Rician amplitude,
    // Gaussian dB) would otherwise cross again and call a 60 dB fade LOS.
    const double mu = los_cn0_dbhz(el_deg);
    const double x = std::clamp(cn0_dbhz, mu - blocked_loss_db, mu);
    r = log_rician_db(x, mu, rician_k_db) -
        log_normal_db(x, mu - blocked_loss_db, blocked_sigma_db);
  }
  if (std::isnan(r)) r = 0.0;
  return std::clamp(r, -max_log_ratio, max_log_ratio);
}

double SensorModel::missing_log_ratio() const {
  const double r = kind == SensorKind::logistic
                       ? logit(missing_p_los)
                       : std::log(missing_given_los) - std::log(missing_given_blocked);
  return std::clamp(r, -max_log_ratio, max_log_ratio);
}

double SensorModel::p_los(double log_ratio) const { return 1.0 / (1.0 + std::exp(-log_ratio)); }

SensorModel read_sensor_model(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open the sensor-model config", path.string());
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    fail("{}: not valid JSON (byte {}): {}", path.string(), e.byte, e.what());
  } catch (const nlohmann::json::exception& e) {
    fail("{}: {} (numbers must be finite)", path.string(), e.what());
  }
  if (!doc.is_object()) fail("{}: the sensor-model config must be a JSON object", path.string());
  SensorModel model;
  for (const auto& [key, value] : doc.items()) {
    if (key == "model") {
      const std::string kind = value.is_string() ? value.get<std::string>() : "";
      if (kind == "logistic")
        model.kind = SensorKind::logistic;
      else if (kind == "mixture")
        model.kind = SensorKind::mixture;
      else
        fail("{}: \"model\" must be \"logistic\" or \"mixture\"", path.string());
      continue;
    }
    const auto& known = keys();
    const auto it =
        std::find_if(known.begin(), known.end(), [&](const auto& k) { return key == k.first; });
    if (it == known.end())
      fail("{}: unknown key \"{}\" (docs/voxel.md lists the keys)", path.string(), key);
    if (!value.is_number()) fail("{}: \"{}\" must be a number", path.string(), key);
    model.*(it->second) = value.get<double>();
  }
  model.validate(path.string());
  return model;
}

std::string sensor_model_json(const SensorModel& model) {
  nlohmann::ordered_json doc;
  doc["model"] = to_string(model.kind);
  for (const auto& [key, member] : keys()) doc[key] = model.*member;
  return doc.dump(2);
}

}  // namespace umbra::voxel

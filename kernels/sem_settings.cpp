#include "kernels/sem_settings.hpp"

#include <cmath>

#include "core/error.hpp"

namespace umbra::kernels {

SemMethod parse_sem_method(std::string_view name) {
  if (name == "naive") return SemMethod::naive;
  if (name == "pyramid") return SemMethod::pyramid;
  if (name == "sweep") return SemMethod::sweep;
  fail("unknown SEM method '{}' (expected naive, pyramid or sweep)", name);
}

std::string_view to_string(SemMethod method) {
  switch (method) {
    case SemMethod::naive:
      return "naive";
    case SemMethod::pyramid:
      return "pyramid";
    case SemMethod::sweep:
      return "sweep";
  }
  return "?";
}

int SemSettings::azimuth_count() const {
  return static_cast<int>(std::lround(360.0 / azimuth_step_deg));
}

int SemSettings::nearest_azimuth(double grid_az_deg) const {
  return nearest_azimuth_index(grid_az_deg, azimuth_step_deg, azimuth_count());
}

void SemSettings::validate() const {
  if (!(azimuth_step_deg >= kMinAzimuthStepDeg) || azimuth_step_deg > 360.0)
    fail("--azimuth-step {} is outside [{}, 360] degrees", azimuth_step_deg, kMinAzimuthStepDeg);
  const double count = 360.0 / azimuth_step_deg;
  if (std::fabs(count - std::round(count)) > 1e-9 * count)
    fail("--azimuth-step {} does not divide 360 degrees (try 0.5, 1, 2, 5, ...)", azimuth_step_deg);
  if (std::isnan(max_distance_m) || max_distance_m <= 0.0)
    fail("--max-distance {} must be a positive number of metres", max_distance_m);
  if (!std::isfinite(observer_height_m) || std::fabs(observer_height_m) > 10000.0)
    fail("--observer-height {} is not a plausible height in metres", observer_height_m);
  if (method == SemMethod::sweep && std::isfinite(max_distance_m))
    fail(
        "--method sweep computes horizons to the DSM edge; drop --max-distance {} or use "
        "--method pyramid",
        max_distance_m);
  if (sweep_strip_rows < 0) fail("internal: sweep strip of {} rows", sweep_strip_rows);
  if (method == SemMethod::sweep && observer_height_m < 0.0)
    fail("--method sweep needs --observer-height >= 0 (got {}); use --method pyramid",
         observer_height_m);
}

}  // namespace umbra::kernels

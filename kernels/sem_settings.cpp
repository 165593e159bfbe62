#include "kernels/sem_settings.hpp"

#include <cmath>

#include "core/error.hpp"

namespace umbra::kernels {

SemMethod parse_sem_method(std::string_view name) {
  if (name == "naive") return SemMethod::naive;
  if (name == "pyramid") return SemMethod::pyramid;
  fail("unknown SEM method '{}' (expected naive or pyramid)", name);
}

std::string_view to_string(SemMethod method) {
  return method == SemMethod::naive ? "naive" : "pyramid";
}

int SemSettings::azimuth_count() const {
  return static_cast<int>(std::lround(360.0 / azimuth_step_deg));
}

void SemSettings::validate() const {
  if (!(azimuth_step_deg > 0.0) || azimuth_step_deg > 360.0)
    fail("--azimuth-step {} is outside (0, 360] degrees", azimuth_step_deg);
  const double count = 360.0 / azimuth_step_deg;
  if (std::fabs(count - std::round(count)) > 1e-9 * count)
    fail("--azimuth-step {} does not divide 360 degrees (try 0.5, 1, 2, 5, ...)", azimuth_step_deg);
  if (std::isnan(max_distance_m) || max_distance_m <= 0.0)
    fail("--max-distance {} must be a positive number of metres", max_distance_m);
  if (!std::isfinite(observer_height_m) || std::fabs(observer_height_m) > 10000.0)
    fail("--observer-height {} is not a plausible height in metres", observer_height_m);
}

}  // namespace umbra::kernels

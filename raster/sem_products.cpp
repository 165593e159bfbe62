#include "raster/sem_products.hpp"

#include <algorithm>
#include <cmath>

#include "core/angles.hpp"

namespace umbra::raster {

std::uint8_t quantise_mask(float elevation_deg) {
  if (std::isnan(elevation_deg)) return kCubeNodata;
  if (elevation_deg <= 0.0f) return 0;
  const double steps = std::ceil(static_cast<double>(elevation_deg) / kCubeStepDeg);
  return static_cast<std::uint8_t>(std::min(steps, 180.0));
}

namespace {
template <class F>
double mean_of(std::span<const float> values, F f) {
  double sum = 0.0;
  for (float v : values) sum += f(static_cast<double>(v));
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}
}  // namespace

double sky_view_factor(std::span<const float> el) {
  return 1.0 - mean_of(el, [](double e) {
           const double s = std::sin(deg_to_rad(std::max(e, 0.0)));
           return s * s;
         });
}

double visible_sky_fraction(std::span<const float> el) {
  return 1.0 - mean_of(el, [](double e) { return std::sin(deg_to_rad(std::max(e, 0.0))); });
}

double mean_mask(std::span<const float> el) {
  return mean_of(el, [](double e) { return e; });
}

double open_sky_share(std::span<const float> el, double cutoff_deg) {
  return mean_of(el, [cutoff_deg](double e) { return e < cutoff_deg ? 1.0 : 0.0; });
}

}  // namespace umbra::raster

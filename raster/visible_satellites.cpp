#include "raster/visible_satellites.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "core/angles.hpp"
#include "kernels/sem_settings.hpp"

namespace umbra::raster {

VisibleStats visible_satellite_stats(std::span<const float> mask, double azimuth_step_deg,
                                     const SkyEpochs& sky) {
  const int azimuths = static_cast<int>(mask.size());
  double count_sum = 0, gdop_sum = 0, pdop_sum = 0;
  int dop_epochs = 0;
  for (const auto& epoch : sky.directions) {
    Eigen::Matrix4d normal = Eigen::Matrix4d::Zero();  // G^T G of the visible set
    int visible = 0;
    for (const auto& [az, el] : epoch) {
      const int k = kernels::nearest_azimuth_index(az, azimuth_step_deg, azimuths);
      const double m = std::isnan(mask[k]) ? 0.0 : static_cast<double>(mask[k]);
      if (el <= std::max(m, sky.cutoff_deg)) continue;
      ++visible;
      const double a = deg_to_rad(az), e = deg_to_rad(el);
      const Eigen::Vector4d g(std::cos(e) * std::sin(a), std::cos(e) * std::cos(a), std::sin(e),
                              1.0);
      normal += g * g.transpose();
    }
    count_sum += visible;
    if (visible < 4) continue;
    const Eigen::FullPivLU<Eigen::Matrix4d> lu(normal);
    if (!lu.isInvertible()) continue;
    const Eigen::Matrix4d q = lu.inverse();
    gdop_sum += std::sqrt(q.trace());
    pdop_sum += std::sqrt(q(0, 0) + q(1, 1) + q(2, 2));
    ++dop_epochs;
  }
  const double epochs = static_cast<double>(std::max<std::size_t>(1, sky.directions.size()));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  return {static_cast<float>(count_sum / epochs),
          dop_epochs ? static_cast<float>(gdop_sum / dop_epochs) : nan,
          dop_epochs ? static_cast<float>(pdop_sum / dop_epochs) : nan};
}

}  // namespace umbra::raster

#include "gnss/sky_table.hpp"

#include <tbb/parallel_for.h>

#include <cmath>

#include "core/angles.hpp"
#include "core/error.hpp"

namespace umbra::gnss {

SkyTable::SkyTable(const OrbitSource& orbits, const Vec3& site_ecef, GpsSeconds start,
                   GpsSeconds end, double node_step_s)
    : start_(start), node_step_(node_step_s) {
  if (!(node_step_s > 0) || !(end >= start)) fail("sky table: empty time span");
  nodes_ = static_cast<std::size_t>(std::ceil((end - start) / node_step_s - 1e-9)) + 1;
  const Eigen::Matrix3d to_enu = gnss::enu_rotation(gnss::geodetic_from_ecef(site_ecef));
  const std::vector<SatId> all = orbits.satellites();
  const std::size_t n = all.size();
  std::vector<Vec3> enu(nodes_ * n, Vec3::Constant(NAN));
  tbb::parallel_for(std::size_t{0}, nodes_, [&](std::size_t k) {
    const GpsSeconds t = start_ + node_step_ * static_cast<double>(k);
    for (std::size_t s = 0; s < n; ++s) {
      const auto p = gnss::position_seen_from(orbits, all[s], t, site_ecef);
      if (p) enu[k * n + s] = (to_enu * (*p - site_ecef)).normalized();
    }
  });
  // Keep the satellites with at least one covered node.
  std::vector<std::size_t> kept;
  for (std::size_t s = 0; s < n; ++s)
    for (std::size_t k = 0; k < nodes_; ++k)
      if (!std::isnan(enu[k * n + s].x())) {
        kept.push_back(s);
        break;
      }
  for (std::size_t s : kept) satellites_.push_back(all[s]);
  enu_.resize(nodes_ * kept.size());
  for (std::size_t k = 0; k < nodes_; ++k)
    for (std::size_t i = 0; i < kept.size(); ++i) enu_[k * kept.size() + i] = enu[k * n + kept[i]];
}

void SkyTable::directions_at(GpsSeconds t, double cutoff_deg,
                             std::vector<SkyDirection>& out) const {
  out.clear();
  const double u = (t - start_) / node_step_;
  if (!(u >= -1e-9) || u > static_cast<double>(nodes_ - 1) + 1e-9)
    fail("sky table: time {:.3f} outside the table's span", t);
  const std::size_t k = std::min(static_cast<std::size_t>(std::max(u, 0.0)), nodes_ - 1);
  const std::size_t k1 = std::min(k + 1, nodes_ - 1);
  const double w = std::clamp(u - static_cast<double>(k), 0.0, 1.0);
  const std::size_t n = satellites_.size();
  const double sin_cutoff = std::sin(deg_to_rad(cutoff_deg));
  for (std::size_t s = 0; s < n; ++s) {
    const Vec3& a = enu_[k * n + s];
    const Vec3& b = enu_[k1 * n + s];
    if (std::isnan(a.x()) || std::isnan(b.x())) continue;
    const Vec3 v = ((1.0 - w) * a + w * b).normalized();
    if (v.z() < sin_cutoff) continue;
    double az = rad_to_deg(std::atan2(v.x(), v.y()));
    if (az < 0) az += 360.0;
    out.push_back(
        {static_cast<std::uint32_t>(s), az, rad_to_deg(std::asin(std::clamp(v.z(), -1.0, 1.0)))});
  }
}

}  // namespace umbra::gnss

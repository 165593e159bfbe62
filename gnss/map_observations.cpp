#include "gnss/map_observations.hpp"

#include <array>
#include <cmath>
#include <map>

#include "core/angles.hpp"
#include "gnss/dsm_frame.hpp"

namespace umbra::gnss {

MapObservations place_observations(std::span<const Observation> observations,
                                   const std::string& crs_wkt, const std::string& source,
                                   std::optional<double> convergence_deg) {
  const EcefToDsm frame(crs_wkt, source);
  MapObservations m;
  m.crs_wkt = crs_wkt;
  const std::size_t n = observations.size();
  m.receiver.reserve(n);
  m.grid_az_deg.reserve(n);
  m.el_deg.reserve(n);
  m.tan_el.reserve(n);
  m.cn0_dbhz.reserve(n);
  m.received.reserve(n);
  m.time.reserve(n);
  std::map<std::array<double, 3>, std::uint32_t> index;
  for (const Observation& o : observations) {
    const Vec3& r = o.receiver;
    auto [it, fresh] =
        index.try_emplace({r.x(), r.y(), r.z()}, static_cast<std::uint32_t>(m.x.size()));
    if (fresh) {
      const Vec3 local = frame.from_ecef(r);
      m.x.push_back(local.x());
      m.y.push_back(local.y());
      m.z.push_back(local.z());
      m.convergence_deg.push_back(
          convergence_deg ? *convergence_deg : frame.grid_convergence_deg(local.x(), local.y()));
    }
    const std::uint32_t p = it->second;
    double az = o.az_deg - m.convergence_deg[p];
    az -= 360.0 * std::floor(az / 360.0);
    m.receiver.push_back(p);
    m.grid_az_deg.push_back(az >= 360.0 ? 0.0 : az);
    m.el_deg.push_back(o.el_deg);
    m.tan_el.push_back(std::tan(deg_to_rad(o.el_deg)));
    m.cn0_dbhz.push_back(o.has_cn0() ? o.cn0_dbhz : NAN);
    m.received.push_back(o.received ? 1 : 0);
    m.time.push_back(o.time);
  }
  return m;
}

}  // namespace umbra::gnss

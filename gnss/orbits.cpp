#include "gnss/orbits.hpp"

#include <algorithm>
#include <cmath>

namespace umbra::gnss {
namespace {

double max_age_s(System system) {
  switch (system) {
    case System::galileo:
      return 4 * 3600.0;
    case System::beidou:
      return 6 * 3600.0;
    case System::glonass:
      return 1800.0;
    default:
      return 2 * 3600.0;
  }
}

// Semi-major axes of the constellations' orbits (m): MEO ~26 560 km (GPS), 25 500 km (GLONASS),
// 29 600 km (Galileo; E14 and E18 were left on 27 980 km, e = 0.16), 27 900 km (BeiDou MEO),
// 42 160 km (GEO/IGSO, QZSS).
bool plausible_semi_major_axis(const KeplerEphemeris& e) {
  const double a = e.sqrt_a * e.sqrt_a;
  switch (e.sat.system) {
    case System::gps:
      return a > 25.5e6 && a < 27.5e6;
    case System::galileo:
      return a > 27.5e6 && a < 30.2e6;
    case System::beidou:
      return a > 27.0e6 && a < 43.0e6;
    case System::qzss:
      return a > 41.5e6 && a < 43.0e6;
    default:
      return true;
  }
}

// A record that disagrees with both neighbours of the same satellite while they agree with
// each other belongs to another satellite or to another time (real IGS files carry both).
constexpr double kNeighbourKm = 5.0;

template <class Eph>
void drop_outliers(std::vector<Eph>& records, std::map<std::string, int>& dropped) {
  std::sort(records.begin(), records.end(),
            [](const Eph& a, const Eph& b) { return a.toe < b.toe; });
  std::vector<bool> bad(records.size(), false);
  for (std::size_t i = 1; i + 1 < records.size(); ++i) {
    const Eph& prev = records[i - 1];
    const Eph& next = records[i + 1];
    const GpsSeconds t = records[i].toe;
    if (t - prev.toe > 2 * max_age_s(prev.sat.system) ||
        next.toe - t > 2 * max_age_s(next.sat.system))
      continue;
    const Vec3 own = satellite_position(records[i], t);
    const double d_prev = (own - satellite_position(prev, t)).norm() / 1e3;
    const double d_next = (own - satellite_position(next, t)).norm() / 1e3;
    const double d_neighbours =
        (satellite_position(prev, t) - satellite_position(next, t)).norm() / 1e3;
    if (d_prev > kNeighbourKm && d_next > kNeighbourKm && d_neighbours < kNeighbourKm)
      bad[i] = true;
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < records.size(); ++i) {
    if (bad[i]) {
      ++dropped["inconsistent with the neighbouring records"];
      continue;
    }
    records[kept++] = records[i];
  }
  records.resize(kept);
}

template <class Eph>
const Eph* nearest(const std::vector<Eph>& records, GpsSeconds t) {
  const Eph* best = nullptr;
  for (const Eph& e : records)
    if (std::fabs(e.toe - t) <= max_age_s(e.sat.system) &&
        (best == nullptr || std::fabs(e.toe - t) < std::fabs(best->toe - t)))
      best = &e;
  return best;
}

}  // namespace

void BroadcastOrbits::add(const NavFile& nav) {
  // Unhealthy records are kept until finish(): their orbits still help to recognise a record
  // that belongs to another satellite.
  for (const KeplerEphemeris& e : nav.kepler) {
    if (!plausible_semi_major_axis(e) || !(e.e >= 0.0 && e.e < 0.2)) {
      ++dropped_["implausible orbit (semi-major axis or eccentricity)"];
    } else if (std::fabs(e.toe - e.toc) > 4 * 3600.0) {
      ++dropped_["ephemeris time far from its clock time"];
    } else {
      kepler_[e.sat].push_back(e);
    }
  }
  for (const GlonassEphemeris& e : nav.glonass) {
    const double r = e.position_m.norm();
    if (!(r > 25.0e6 && r < 26.2e6))
      ++dropped_["implausible orbit (semi-major axis or eccentricity)"];
    else
      glonass_[e.sat].push_back(e);
  }
}

namespace {
template <class Eph>
void drop_unhealthy(std::vector<Eph>& records, std::map<std::string, int>& dropped) {
  const auto end = std::remove_if(records.begin(), records.end(), [&](const Eph& e) {
    if (e.health == 0) return false;
    ++dropped["unhealthy"];
    return true;
  });
  records.erase(end, records.end());
}
}  // namespace

void BroadcastOrbits::finish() {
  for (auto& [sat, records] : kepler_) {
    drop_outliers(records, dropped_);
    drop_unhealthy(records, dropped_);
  }
  for (auto& [sat, records] : glonass_) {
    drop_outliers(records, dropped_);
    drop_unhealthy(records, dropped_);
  }
}

std::optional<Vec3> BroadcastOrbits::position(const SatId& sat, GpsSeconds t) const {
  if (sat.system == System::glonass) {
    auto it = glonass_.find(sat);
    if (it == glonass_.end()) return std::nullopt;
    const GlonassEphemeris* e = nearest(it->second, t);
    if (e == nullptr) return std::nullopt;
    return satellite_position(*e, t);
  }
  auto it = kepler_.find(sat);
  if (it == kepler_.end()) return std::nullopt;
  const KeplerEphemeris* e = nearest(it->second, t);
  if (e == nullptr) return std::nullopt;
  return satellite_position(*e, t);
}

std::optional<Vec3> position_seen_from(const OrbitSource& orbits, const SatId& sat, GpsSeconds t_rx,
                                       const Vec3& rx) {
  double tau = 0.075;  // s, about 22 500 km of flight
  std::optional<Vec3> p;
  for (int i = 0; i < 3; ++i) {
    p = orbits.position(sat, t_rx - tau);
    if (!p) return std::nullopt;
    tau = (*p - rx).norm() / kSpeedOfLight;
  }
  const double angle = kWgs84EarthRotation * tau;  // the Earth turns while the signal flies
  return Vec3(std::cos(angle) * p->x() + std::sin(angle) * p->y(),
              -std::sin(angle) * p->x() + std::cos(angle) * p->y(), p->z());
}

std::vector<SatId> BroadcastOrbits::satellites() const {
  std::vector<SatId> sats;
  for (const auto& [sat, records] : kepler_)
    if (!records.empty()) sats.push_back(sat);
  for (const auto& [sat, records] : glonass_)
    if (!records.empty()) sats.push_back(sat);
  std::sort(sats.begin(), sats.end());
  return sats;
}

std::size_t BroadcastOrbits::kept_records() const {
  std::size_t n = 0;
  for (const auto& [sat, records] : kepler_) n += records.size();
  for (const auto& [sat, records] : glonass_) n += records.size();
  return n;
}

std::optional<GpsSeconds> BroadcastOrbits::median_reference_time() const {
  std::vector<GpsSeconds> t;
  for (const auto& [sat, records] : kepler_)
    for (const KeplerEphemeris& e : records) t.push_back(e.toe);
  for (const auto& [sat, records] : glonass_)
    for (const GlonassEphemeris& e : records) t.push_back(e.toe);
  if (t.empty()) return std::nullopt;
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

std::optional<Vec3> OrbitsWithFallback::position(const SatId& sat, GpsSeconds t) const {
  if (auto p = primary_->position(sat, t)) return p;
  return fallback_->position(sat, t);
}

std::vector<SatId> OrbitsWithFallback::satellites() const {
  std::vector<SatId> all = primary_->satellites();
  for (const SatId& sat : fallback_->satellites())
    if (std::find(all.begin(), all.end(), sat) == all.end()) all.push_back(sat);
  std::sort(all.begin(), all.end());
  return all;
}

}  // namespace umbra::gnss

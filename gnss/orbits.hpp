#pragma once
// Broadcast orbits of every satellite in one or more navigation files: plausibility checks
// that drop bad records (and count why), the choice of the ephemeris valid at an epoch, and
// satellite positions at signal transmission for a receiver.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gnss/ephemeris.hpp"
#include "gnss/rinex_nav.hpp"

namespace umbra::gnss {

class BroadcastOrbits {
 public:
  void add(const NavFile& nav);
  // Runs the plausibility checks once every file is added (positions use only kept records).
  void finish();

  // Position (ECEF, m, at time t itself) from the ephemeris nearest t within its validity
  // (GPS/QZSS 2 h, Galileo 4 h, BeiDou 6 h, GLONASS 30 min, as RTKLIB), nullopt if none.
  std::optional<Vec3> position(const SatId& sat, GpsSeconds t) const;
  // Position at the transmission of a signal received at t_rx by a receiver at rx (light time
  // iterated), expressed in the ECEF frame of t_rx (Earth rotation during the flight applied).
  std::optional<Vec3> position_seen_from(const SatId& sat, GpsSeconds t_rx, const Vec3& rx) const;

  // Satellites with at least one kept record.
  std::vector<SatId> satellites() const;
  std::size_t kept_records() const;
  // Reason -> records dropped ("unhealthy", "implausible orbit", ...).
  const std::map<std::string, int>& dropped() const { return dropped_; }

 private:
  std::map<SatId, std::vector<KeplerEphemeris>> kepler_;
  std::map<SatId, std::vector<GlonassEphemeris>> glonass_;
  std::map<std::string, int> dropped_;
};

}  // namespace umbra::gnss

#pragma once
// Broadcast orbits of every satellite in one or more navigation files: plausibility checks
// that drop bad records (and count why), the choice of the ephemeris valid at an epoch, and
// satellite positions at signal transmission for a receiver.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gnss/ephemeris.hpp"
#include "gnss/rinex_nav.hpp"

namespace umbra::gnss {

// Anything that gives satellite positions: broadcast ephemerides or precise orbits.
class OrbitSource {
 public:
  virtual ~OrbitSource() = default;
  // Position (ECEF, m, in the frame of time t) at GPS time t; nullopt where not covered.
  virtual std::optional<Vec3> position(const SatId& sat, GpsSeconds t) const = 0;
  virtual std::vector<SatId> satellites() const = 0;
};

// Position at the transmission of a signal received at t_rx by a receiver at rx (light time
// iterated), in the ECEF frame of t_rx (the Earth's rotation during the flight applied).
std::optional<Vec3> position_seen_from(const OrbitSource& orbits, const SatId& sat, GpsSeconds t_rx,
                                       const Vec3& rx);

// Precise orbits where they cover the time, broadcast ones elsewhere (an SP3 file with gaps,
// or a satellite it lacks): `umbra obs --sp3 S --nav N`.
class OrbitsWithFallback final : public OrbitSource {
 public:
  OrbitsWithFallback(std::unique_ptr<OrbitSource> primary, std::unique_ptr<OrbitSource> fallback)
      : primary_(std::move(primary)), fallback_(std::move(fallback)) {}
  std::optional<Vec3> position(const SatId& sat, GpsSeconds t) const override;
  std::vector<SatId> satellites() const override;  // both sets

 private:
  std::unique_ptr<OrbitSource> primary_, fallback_;
};

class BroadcastOrbits final : public OrbitSource {
 public:
  void add(const NavFile& nav);
  // Runs the plausibility checks once every file is added (positions use only kept records).
  void finish();

  // Position (ECEF, m, at time t itself) from the ephemeris nearest t within its validity
  // (GPS/QZSS 2 h, Galileo 4 h, BeiDou 6 h, GLONASS 30 min, as RTKLIB), nullopt if none.
  std::optional<Vec3> position(const SatId& sat, GpsSeconds t) const override;
  // Satellites with at least one kept record.
  std::vector<SatId> satellites() const override;
  std::size_t kept_records() const;
  // The median reference time (toe) of the kept records: the day a file is about.
  std::optional<GpsSeconds> median_reference_time() const;
  // Reason -> records dropped ("unhealthy", "implausible orbit", ...).
  const std::map<std::string, int>& dropped() const { return dropped_; }

 private:
  std::map<SatId, std::vector<KeplerEphemeris>> kepler_;
  std::map<SatId, std::vector<GlonassEphemeris>> glonass_;
  std::map<std::string, int> dropped_;
};

}  // namespace umbra::gnss

#pragma once
// What every observation reader shares: turning one epoch's received signals into table rows
// (with the missing rows of the tracked systems) and keeping the stats.
#include <functional>
#include <set>
#include <utility>
#include <vector>

#include "gnss/observations.hpp"
#include "gnss/trajectory.hpp"

namespace umbra::gnss {

// Turns one epoch's received signals into rows, adds the missing rows and keeps the stats.
class EpochEmitter {
 public:
  EpochEmitter(const OrbitSource& orbits, const ObservationOptions& options,
               const std::function<void(const Observation&)>& sink, ObservationStats& stats)
      : orbits_(orbits), options_(options), sink_(sink), stats_(stats) {}

  // Satellites that can be missing: those of the systems the receiver records.
  void track(const std::set<System>& systems) {
    for (const SatId& sat : orbits_.satellites())
      if (systems.count(sat.system)) candidates_.push_back(sat);
  }

  // The receiver of the epoch at t, in the order every reader takes: the --truth trajectory's
  // position (none where it does not cover t), else --receiver, else `own()`, the file's own
  // position for this epoch (asked only then; none where the file gives none).
  template <class Own>
  std::optional<Vec3> receiver_at(GpsSeconds t, Own&& own) const {
    if (options_.trajectory != nullptr) return options_.trajectory->at(t);
    if (options_.receiver) return options_.receiver;
    return own();
  }

  // The epoch's rows at `receiver`; without one it is counted (epochs_without_position) and
  // skipped.
  void epoch(GpsSeconds t, const std::optional<Vec3>& at,
             const std::vector<std::pair<SatId, double>>& signals) {
    if (!at) {
      ++stats_.epochs_without_position;
      return;
    }
    const Vec3& receiver = *at;
    if (stats_.epochs == 0) stats_.first = t;
    stats_.last = t;
    ++stats_.epochs;
    received_.clear();
    for (const auto& [sat, cn0] : signals) {
      if (received_.count(sat)) continue;  // one row per satellite and epoch
      const auto p = position_seen_from(orbits_, sat, t, receiver);
      if (!p) {
        ++stats_.no_orbit;
        continue;
      }
      received_.insert(sat);
      const AzEl ae = azimuth_elevation(receiver, *p);
      // A received signal without a C/N0 (the file records none) stays received.
      const Observation o{t, sat, ae.az_deg, ae.el_deg, cn0 > 0 ? cn0 : NAN, receiver, true};
      sink_(o);
      count(o);
    }
    for (const SatId& sat : candidates_) {
      if (received_.count(sat)) continue;
      const auto p = position_seen_from(orbits_, sat, t, receiver);
      if (!p) continue;
      const AzEl ae = azimuth_elevation(receiver, *p);
      if (ae.el_deg < options_.cutoff_deg) continue;
      const Observation o{t, sat, ae.az_deg, ae.el_deg, NAN, receiver, false};
      sink_(o);
      count(o);
    }
  }

 private:
  void count(const Observation& o) {
    const System system = o.sat.system;
    ++stats_.rows_per_satellite[o.sat];
    if (o.missing()) {
      ++stats_.missing[system];
      return;
    }
    ++stats_.received[system];
    if (!o.has_cn0()) {
      ++stats_.received_without_cn0[system];
      return;
    }
    auto [lo, fresh_lo] = stats_.cn0_min.try_emplace(system, o.cn0_dbhz);
    if (!fresh_lo) lo->second = std::min(lo->second, o.cn0_dbhz);
    auto [hi, fresh_hi] = stats_.cn0_max.try_emplace(system, o.cn0_dbhz);
    if (!fresh_hi) hi->second = std::max(hi->second, o.cn0_dbhz);
    stats_.cn0_sum[system] += o.cn0_dbhz;
  }

  const OrbitSource& orbits_;
  const ObservationOptions& options_;
  const std::function<void(const Observation&)>& sink_;
  ObservationStats& stats_;
  std::vector<SatId> candidates_;
  std::set<SatId> received_;
};

// L1-band signals (GPS L1, Galileo E1, QZSS L1, SBAS L1, BeiDou B1I/B1C, GLONASS G1): the
// C/N0 that the table reports when a phone logs several bands. Carrier 0: not logged (v1.4).
bool l1_band(double carrier_hz);

// Signals received but not one of them with an orbit: the navigation data are for another
// time (or other systems).
void require_orbit_coverage(const std::filesystem::path& input, const ObservationStats& stats);

}  // namespace umbra::gnss

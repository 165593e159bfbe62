#pragma once
// The observation table (DESIGN.md's data model): one row per epoch and satellite, with the
// receiver position, the satellite direction and the C/N0, or no C/N0 for a satellite above the
// cut-off that the epoch did not receive (an explicit missing row).
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <ostream>
#include <vector>

#include "gnss/orbits.hpp"

namespace umbra::gnss {

struct Observation {
  GpsSeconds time = 0;
  SatId sat;
  double az_deg = 0;
  double el_deg = 0;
  double cn0_dbhz = NAN;         // NaN: missing, or received by a file that records no C/N0
  Vec3 receiver = Vec3::Zero();  // ECEF m
  bool received = true;          // false: predicted above the cut-off, not received
  bool missing() const { return !received; }
  bool has_cn0() const { return received && std::isfinite(cn0_dbhz); }
};

class Trajectory;

struct ObservationOptions {
  double cutoff_deg = 5.0;                 // missing rows only above it; received always kept
  std::optional<Vec3> receiver;            // overrides the file's position
  const Trajectory* trajectory = nullptr;  // per-epoch positions; epochs it misses are skipped
};

// What a conversion saw, for `umbra obs --summary` and the log.
struct ObservationStats {
  std::uint64_t epochs = 0;
  GpsSeconds first = 0, last = 0;
  std::map<System, std::uint64_t> received, missing;  // rows per system
  std::map<System, double> cn0_sum, cn0_min, cn0_max;
  std::map<SatId, std::uint64_t> rows_per_satellite;
  std::uint64_t no_orbit = 0;  // received signals of satellites the orbits do not cover
  std::uint64_t epochs_without_position = 0;  // outside the trajectory: skipped
  std::uint64_t rows_skipped = 0;  // input rows that could not be read (damaged), skipped
  std::int64_t first_skipped_line = 0;
  std::vector<std::string> systems_without_cn0;
  std::map<System, std::uint64_t> received_without_cn0;  // received, C/N0 unknown
};

// The first line of a CSV observation table in a map CRS.
inline constexpr const char* kReceiverCrsComment = "# receiver_crs=";

// Streams the observation table of a RINEX observation file to `sink`, epoch by epoch.
ObservationStats observations_from_rinex(const std::filesystem::path& rinex,
                                         const OrbitSource& orbits,
                                         const ObservationOptions& options,
                                         const std::function<void(const Observation&)>& sink);

// The same for an Android GnssLogger log: epochs by TimeNanos, the L1-band C/N0 of each
// satellite, the receiver from the nearest Fix row (GPS provider first) unless given.
ObservationStats observations_from_gnsslogger(const std::filesystem::path& path,
                                              const OrbitSource& orbits,
                                              const ObservationOptions& options,
                                              const std::function<void(const Observation&)>& sink);
struct GnssLoggerLog;
// Each epoch of a parsed GnssLogger log (the Raw rows sharing a TimeNanos): its GPS time, its
// first line and its L1-band signals (satellite, C/N0), in file order; orbits not needed.
void for_each_gnsslogger_epoch(
    const GnssLoggerLog& log,
    const std::function<void(GpsSeconds, int, const std::vector<std::pair<SatId, double>>&)>& f);
// True for a GnssLogger log (a "# Version" or "# Raw," line among the first ones).
bool is_gnsslogger_log(const std::filesystem::path& path);

// CSV with the header gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,rx_x,rx_y,rx_z,received (cn0
// empty for a missing signal or an unknown C/N0, received 1 or 0, receiver in ECEF metres).
// A table in a map CRS (`umbra obs --crs`) starts with the line "# receiver_crs=CRS" and names
// its receiver columns rx_e,rx_n,rx_h (easting, northing, ellipsoidal height).
void write_observation_csv_header(std::ostream& out, const std::string& receiver_crs = "");
void write_observation_csv_row(std::ostream& out, const Observation& o);

}  // namespace umbra::gnss

#pragma once
// Android GnssLogger logs (v1.4, v2.0.x, v3.0.x and the GSDC exports): `Raw`, `Status` and
// `Fix` rows, each read by the column names of its "# Raw,..." / "# Status,..." / "# Fix,..."
// header line (v1.4 writes " Svid" with a leading space; names are trimmed). Nanosecond clock
// fields are 64-bit integers: a double loses FullBiasNanos's last digits.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "gnss/satellite.hpp"
#include "gnss/time.hpp"

namespace umbra::gnss {

struct GnssLoggerRaw {
  std::int64_t time_nanos = 0;       // receiver hardware clock
  std::int64_t full_bias_nanos = 0;  // hardware clock - GPS time, whole ns
  double bias_nanos = 0;             // sub-ns part of the bias
  double time_offset_nanos = 0;      // measurement time - TimeNanos
  std::optional<SatId> sat;          // nullopt: a GLONASS satellite known only by frequency
  int constellation = 0;             // Android's ConstellationType
  int svid = 0;
  double cn0_dbhz = 0;
  double carrier_hz = 0;  // 0 when the log has no CarrierFrequencyHz
  std::int64_t received_sv_time_nanos = 0;
  int state = 0;
  int line = 0;
  // GPS time of the measurement: TimeNanos + TimeOffsetNanos - (FullBiasNanos + BiasNanos).
  std::int64_t gps_time_ns() const;  // rounded to whole ns
  GpsSeconds gps_time() const;
};

struct GnssLoggerFix {
  std::string provider;  // gps, fused/FLP, network/NLP
  double lat_deg = 0, lon_deg = 0, altitude_m = 0, accuracy_m = 0;
  std::int64_t unix_ms = 0;
  int line = 0;
};

struct GnssLoggerStatus {
  std::int64_t unix_ms = 0;
  std::optional<SatId> sat;
  double carrier_hz = 0, cn0_dbhz = 0, az_deg = 0, el_deg = 0;
  bool used_in_fix = false;
  int line = 0;
};

struct GnssLoggerLog {
  std::string version;  // from "# Version:", as written
  std::vector<GnssLoggerRaw> raw;
  std::vector<GnssLoggerFix> fixes;
  std::vector<GnssLoggerStatus> status;
  int raw_without_gps_time = 0;  // Raw rows with no FullBiasNanos (clock not yet set): skipped
  // Rows skipped as damaged: Fix/Status rows with a garbled field, any row with more fields
  // than its header (an extra comma shifts every later field).
  int unreadable_rows = 0;
  int first_unreadable_line = 0;
  int truncated_last_line = 0;  // the line number of a partial last Raw row (skipped), or 0
};

GnssLoggerLog read_gnsslogger(const std::filesystem::path& path);
// Android ConstellationType + Svid -> RINEX satellite (GPS 1, SBAS 2, GLONASS 3, QZSS 4,
// BeiDou 5, Galileo 6, NavIC 7); nullopt for a GLONASS frequency-only Svid (93-106).
std::optional<SatId> android_satellite(int constellation, int svid);

}  // namespace umbra::gnss

#pragma once
// smartLoc (TU Chemnitz) raw u-blox exports, such as tu_chemnitz_berlin_1_raw.csv: `;`-separated,
// one row per received signal with the epoch's ground-truth position (GT Lat / Lon / Height
// above the ellipsoid), the NAV-RAWX fields (gnssId, svId, cno, ...) and a per-signal NLOS flag
// from a 3D city model (0 LOS, 1 NLOS, # unknown). Columns are found by their names (the text
// before " (" or " ["), so the order may change.
#include <filesystem>
#include <functional>
#include <map>
#include <utility>

#include "gnss/observations.hpp"

namespace umbra::gnss {

// True for a file whose first line is a `;`-separated header with a GNSS identifier, a
// Carrier-to-noise and an NLOS column.
bool is_smartloc_raw(const std::filesystem::path& path);

// The file's NLOS flags by epoch and satellite (true: NLOS); signals flagged '#' are absent.
using NlosFlags = std::map<std::pair<GpsSeconds, SatId>, bool>;

// The observation table of such a file: epochs by GPSWeek / GPSSecondsOfWeek, the receiver at the
// ground truth unless options give one; SBAS signals are left out (no orbits). `flags`, when
// given, receives the NLOS flags of the received signals, all of them before `sink` sees the
// first row.
ObservationStats observations_from_smartloc(const std::filesystem::path& path,
                                            const OrbitSource& orbits,
                                            const ObservationOptions& options,
                                            const std::function<void(const Observation&)>& sink,
                                            NlosFlags* flags = nullptr);

}  // namespace umbra::gnss

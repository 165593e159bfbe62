#pragma once
// Reads the observation table's CSV (the columns `umbra obs` writes, found by name; others are
// ignored). Receivers come back in ECEF: a table in a map CRS (its "# receiver_crs=" line and
// rx_e,rx_n,rx_h columns) is converted by `to_ecef`, and refused when none is given.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "gnss/observations.hpp"

namespace umbra::gnss {

// (crs, e, n, h) -> ECEF; throws umbra::Error for a CRS it cannot use.
using ReceiverToEcef =
    std::function<std::vector<Vec3>(const std::string& crs, const std::vector<Vec3>& enh)>;

std::vector<Observation> read_observation_csv(const std::filesystem::path& path,
                                              const ReceiverToEcef& to_ecef = {});

}  // namespace umbra::gnss

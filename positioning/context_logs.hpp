#pragma once
// Context detection needs only what each epoch received and how strongly, not where the
// satellites are: a GnssLogger log or a RINEX observation file is read as it is, without orbits
// (the UCL quad log has no broadcast ephemeris anywhere; the table form would need one).
#include <filesystem>
#include <optional>
#include <vector>

#include "gnss/observations.hpp"

namespace umbra::positioning {

// The received signals of a GnssLogger log (L1 band, one per satellite and epoch) or a RINEX
// observation file (each system's C/N0 observable) as observation rows (time, satellite, C/N0;
// no direction, no receiver); nullopt for a file that is neither (an observation table).
std::optional<std::vector<gnss::Observation>> received_signals_of_log(
    const std::filesystem::path& path);

}  // namespace umbra::positioning

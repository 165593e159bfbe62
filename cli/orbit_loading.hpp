#pragma once
// Orbits from --nav files (broadcast) or an --sp3 file, with what was dropped in the log;
// shared by the commands that need satellite positions.
#include <memory>
#include <string>
#include <vector>

#include "gnss/orbits.hpp"

namespace umbra::cli {

std::unique_ptr<gnss::OrbitSource> load_orbits(const std::vector<std::string>& nav,
                                               const std::string& sp3, const char* command);

}  // namespace umbra::cli

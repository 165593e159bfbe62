#pragma once
// Reads the observation table's CSV (the columns `umbra obs` writes, found by name; others are
// ignored).
#include <filesystem>
#include <vector>

#include "gnss/observations.hpp"

namespace umbra::gnss {

std::vector<Observation> read_observation_csv(const std::filesystem::path& path);

}  // namespace umbra::gnss

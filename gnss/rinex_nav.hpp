#pragma once
// RINEX navigation files: 2.x GPS ("N") and GLONASS ("G") files, 3.0x mixed files (GPS,
// GLONASS, Galileo, BeiDou, QZSS; SBAS and NavIC records are skipped and counted). Fields are
// read by their fixed columns, 'D' exponents included. Any malformed record is an error naming
// the file and line.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "gnss/ephemeris.hpp"

namespace umbra::gnss {

struct NavFile {
  double version = 0;
  std::vector<KeplerEphemeris> kepler;
  std::vector<GlonassEphemeris> glonass;
  std::map<char, int> skipped;  // system letter -> records of systems umbra does not compute
};

NavFile read_rinex_nav(const std::filesystem::path& path);

}  // namespace umbra::gnss

#pragma once
// Satellite identifiers, RINEX style: a system letter and a number ("G05", "R24", "C59").
#include <compare>
#include <optional>
#include <string>
#include <string_view>

namespace umbra::gnss {

enum class System : char {
  gps = 'G',
  glonass = 'R',
  galileo = 'E',
  beidou = 'C',
  qzss = 'J',
  sbas = 'S',
  irnss = 'I',
};

std::optional<System> system_from_letter(char letter);
std::string_view system_name(System system);  // "GPS", "GLONASS", ...

struct SatId {
  System system = System::gps;
  int prn = 0;
  std::string str() const;  // "G05"
  auto operator<=>(const SatId&) const = default;
};

// "G05", "G 5", "R24" -> SatId; nullopt when the letter or the number is not one.
std::optional<SatId> parse_sat_id(std::string_view text);

}  // namespace umbra::gnss

#include "gnss/satellite.hpp"

#include <fmt/format.h>

#include <cctype>

namespace umbra::gnss {

std::optional<System> system_from_letter(char letter) {
  switch (letter) {
    case 'G':
      return System::gps;
    case 'R':
      return System::glonass;
    case 'E':
      return System::galileo;
    case 'C':
      return System::beidou;
    case 'J':
      return System::qzss;
    case 'S':
      return System::sbas;
    case 'I':
      return System::irnss;
    default:
      return std::nullopt;
  }
}

std::string_view system_name(System system) {
  switch (system) {
    case System::gps:
      return "GPS";
    case System::glonass:
      return "GLONASS";
    case System::galileo:
      return "Galileo";
    case System::beidou:
      return "BeiDou";
    case System::qzss:
      return "QZSS";
    case System::sbas:
      return "SBAS";
    case System::irnss:
      return "NavIC";
  }
  return "?";
}

std::string SatId::str() const { return fmt::format("{}{:02d}", static_cast<char>(system), prn); }

std::optional<SatId> parse_sat_id(std::string_view text) {
  if (text.size() < 2) return std::nullopt;
  const auto system = system_from_letter(text[0]);
  if (!system) return std::nullopt;
  int prn = 0;
  bool digits = false;
  for (char c : text.substr(1)) {
    if (c == ' ' && !digits) continue;
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
    prn = prn * 10 + (c - '0');
    if (prn > 999) return std::nullopt;
    digits = true;
  }
  if (!digits || prn < 1 || prn > 999) return std::nullopt;
  return SatId{*system, prn};
}

}  // namespace umbra::gnss

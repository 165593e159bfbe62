#pragma once
// RINEX observation files 2.10/2.11 and 3.0x, all systems, streamed epoch by epoch so that a
// file of any size is read in bounded memory. Observation types come from the header
// ("# / TYPES OF OBSERV", "SYS / # / OBS TYPES"); umbra reads values by type name, never by
// position. Epoch flags 2-5 (header records inside the data) and 6 (cycle slips) are skipped;
// flag 1 (power failure) epochs are kept.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gnss/geodesy.hpp"
#include "gnss/satellite.hpp"
#include "gnss/time.hpp"

namespace umbra::gnss {

struct ObsHeader {
  double version = 0;
  char system = 'G';                                 // file system: G, R, E, C, J, S or M
  std::map<System, std::vector<std::string>> types;  // observation types per system, as in the file
  std::optional<Vec3> approx_position;               // APPROX POSITION XYZ (ECEF m), if not 0
  double interval_s = 0;                             // INTERVAL, 0 when absent
};

struct SatObservation {
  SatId sat;
  std::vector<double> values;     // one per header type of the satellite's system; NaN blank
  std::vector<std::uint8_t> lli;  // loss-of-lock indicator per value (0 when blank)
  std::vector<std::uint8_t> ssi;  // signal-strength indicator 1-9 per value (0 when blank)
};

struct ObsEpoch {
  GpsSeconds time = 0;  // receiver time tag (GPST)
  int flag = 0;
  std::vector<SatObservation> sats;
};

class RinexObsReader {
 public:
  explicit RinexObsReader(const std::filesystem::path& path);
  const ObsHeader& header() const { return header_; }
  // The next epoch of observations (flags 0 and 1); false at the end of the file.
  bool next(ObsEpoch& epoch);
  // Index of an observation type for a system ("S1", "S1C"), or -1.
  int type_index(System system, const std::string& type) const;
  // The C/N0 observable umbra uses for a system: the first S1* type (S2I for BeiDou B1I when
  // it has no S1*); empty when the file records no signal strength for it.
  std::string cn0_type(System system) const;
  // Every system the file records, with the index of its C/N0 observable (-1: none recorded).
  std::map<System, int> cn0_columns() const;
  // One epoch's received signals of the recorded systems: (satellite, C/N0 or NaN).
  static std::vector<std::pair<SatId, double>> signals_of(const ObsEpoch& epoch,
                                                          const std::map<System, int>& columns);

 private:
  bool read_line(std::string& line);
  template <class... Args>
  [[noreturn]] void error(fmt::format_string<Args...> format, Args&&... args) const;
  void read_header();
  bool next_v2(ObsEpoch& epoch);
  bool next_v3(ObsEpoch& epoch);

  std::filesystem::path path_;
  std::ifstream in_;
  int line_ = 0;
  ObsHeader header_;
};

}  // namespace umbra::gnss

#pragma once
// The compact binary form of the observation table, for sets too large for CSV. Rows are
// grouped by epoch: a 16-byte file header ("UMBRAOBS", format 2), then per epoch a 34-byte
// block (GPS seconds f64, receiver ECEF x/y/z f64, row count u16) and 9 bytes per row (system
// char, PRN u16, azimuth u16 and elevation and C/N0 i16 in hundredths; C/N0 -32768 for a
// missing signal), all little-endian. Times and receivers are exact; angles and C/N0 keep 0.01.
// About 13 bytes a row for a phone's 15-20 satellites per epoch, against ~76 in CSV.
#include <filesystem>
#include <ostream>
#include <vector>

#include "gnss/observation_csv.hpp"
#include "gnss/observations.hpp"

namespace umbra::gnss {

inline constexpr char kObservationMagic[8] = {'U', 'M', 'B', 'R', 'A', 'O', 'B', 'S'};
inline constexpr std::uint32_t kObservationFormat = 3;

// Rows must arrive epoch by epoch (as observations_from_* give them).
class ObservationBinaryWriter {
 public:
  explicit ObservationBinaryWriter(std::ostream& out);
  ~ObservationBinaryWriter();  // does not flush: call finish()
  void write(const Observation& o);
  void finish();

 private:
  void flush();
  std::ostream& out_;
  std::vector<Observation> epoch_;
};

bool is_observation_binary(const std::filesystem::path& path);
std::vector<Observation> read_observation_binary(const std::filesystem::path& path);

// Either form, by its first bytes. The binary form has no receiver column.
std::vector<Observation> read_observation_table(const std::filesystem::path& path,
                                                const ReceiverToEcef& to_ecef = {},
                                                ReceiverColumn* receivers = nullptr,
                                                std::vector<TextColumn>* text_columns = nullptr);

}  // namespace umbra::gnss

#pragma once
// Reads the observation table's CSV (the columns `umbra obs` writes, found by name; others are
// ignored). Receivers come back in ECEF: a table in a map CRS (its "# receiver_crs=" line and
// rx_e,rx_n,rx_h columns) is converted by `to_ecef`, and refused when none is given.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "gnss/observations.hpp"

namespace umbra::gnss {

// (crs, e, n, h) -> ECEF; throws umbra::Error for a CRS it cannot use.
using ReceiverToEcef =
    std::function<std::vector<Vec3>(const std::string& crs, const std::vector<Vec3>& enh)>;

// The optional `receiver` column (the simulator's receiver ids): per row an index into `names`,
// in first-seen order. Empty when the table has no such column (one receiver).
struct ReceiverColumn {
  std::vector<std::uint32_t> index;
  std::vector<std::string> names;
  bool empty() const { return names.empty(); }
};

// Further columns a caller reads by name (a class label, a discriminator output): per row its
// text, in row order; `found` false (and no values) when the table has no such column.
struct TextColumn {
  std::string name;
  bool found = false;
  std::vector<std::string> values;
};

std::vector<Observation> read_observation_csv(const std::filesystem::path& path,
                                              const ReceiverToEcef& to_ecef = {},
                                              ReceiverColumn* receivers = nullptr,
                                              std::vector<TextColumn>* text_columns = nullptr);

}  // namespace umbra::gnss

#pragma once
// A table's own receiver sigmas: the rx_sigma_h_m / rx_sigma_v_m columns that `umbra simulate`
// writes (the sigma each reported position was drawn with; a receiver's own accuracy estimate
// is the same kind of number), read by `umbra voxel --position-samples` and `umbra heights
// --position-sigma table`.
#include <filesystem>
#include <vector>

#include "gnss/observation_csv.hpp"

namespace umbra::gnss {

inline constexpr const char* kReceiverSigmaColumns[2] = {"rx_sigma_h_m", "rx_sigma_v_m"};

// Per row: empty where the table has no such column, NaN where a row leaves its cell empty.
struct ReceiverSigmas {
  std::vector<double> h_m, v_m;
};

// The two columns to ask read_observations for.
std::vector<TextColumn> receiver_sigma_columns();

// The columns as numbers; a cell that is not a sigma in 0 .. 100 m is refused naming the table
// and the data row.
ReceiverSigmas parse_receiver_sigmas(const std::filesystem::path& table,
                                     const std::vector<TextColumn>& columns);

}  // namespace umbra::gnss

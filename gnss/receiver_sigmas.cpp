#include "gnss/receiver_sigmas.hpp"

#include <cmath>

#include "core/csv.hpp"
#include "core/error.hpp"

namespace umbra::gnss {

std::vector<TextColumn> receiver_sigma_columns() {
  std::vector<TextColumn> columns(2);
  for (std::size_t c = 0; c < 2; ++c) columns[c].name = kReceiverSigmaColumns[c];
  return columns;
}

ReceiverSigmas parse_receiver_sigmas(const std::filesystem::path& table,
                                     const std::vector<TextColumn>& columns) {
  ReceiverSigmas out;
  std::vector<double>* into[] = {&out.h_m, &out.v_m};
  for (std::size_t c = 0; c < 2 && c < columns.size(); ++c) {
    if (!columns[c].found) continue;
    std::vector<double>& values = *into[c];
    values.reserve(columns[c].values.size());
    for (const std::string& text : columns[c].values) {
      if (text.empty()) {
        values.push_back(NAN);
        continue;
      }
      const std::optional<double> v = csv::to_number(text);
      if (!v || !(*v >= 0 && *v <= 100))
        fail("{}: data row {}: {} '{}' is not a sigma in 0 .. 100 m", table.string(),
             values.size() + 1, columns[c].name, text);
      values.push_back(*v);
    }
  }
  return out;
}

}  // namespace umbra::gnss

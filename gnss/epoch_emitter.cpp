#include "gnss/epoch_emitter.hpp"

#include <cmath>

#include "core/error.hpp"

namespace umbra::gnss {

bool l1_band(double carrier_hz) {
  return carrier_hz == 0 || std::fabs(carrier_hz - 1575.42e6) < 10e6 ||
         std::fabs(carrier_hz - 1561.098e6) < 5e6 || (carrier_hz > 1592e6 && carrier_hz < 1610e6);
}

void require_orbit_coverage(const std::filesystem::path& input, const ObservationStats& stats) {
  std::uint64_t rows = 0;
  for (const auto& [system, n] : stats.received) rows += n;
  if (rows == 0 && stats.no_orbit > 0) {
    const Calendar c = calendar_from_gps(stats.first);
    fail(
        "{}: the orbits cover none of its {} signals (first epoch {:04d}-{:02d}-{:02d} "
        "{:02d}:{:02d} GPST); give navigation data of that day and of its systems",
        input.string(), stats.no_orbit, c.year, c.month, c.day, c.hour, c.minute);
  }
}

}  // namespace umbra::gnss

#include "gnss/visibility_csv.hpp"

#include <fmt/format.h>

#include <cmath>

namespace umbra::gnss {
namespace {

const char* name(Predicted p) {
  switch (p) {
    case Predicted::los:
      return "los";
    case Predicted::blocked:
      return "blocked";
    default:
      return "outside";
  }
}

std::string mean_or_empty(double sum, std::uint64_t n) {
  return n > 0 ? fmt::format("{:.2f}", sum / static_cast<double>(n)) : "";
}

}  // namespace

void write_visibility_rows_csv(std::ostream& out, const VisibilityResult& r) {
  out << "gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,x,y,mask_deg,predicted,received\n";
  for (const VisibilityRow& row : r.rows) {
    const Observation& o = *row.obs;
    out << fmt::format("{},{:.3f},{},{:.4f},{:.4f},{},{:.3f},{:.3f},{},{},{}\n", gps_week(o.time),
                       time_of_week(o.time), o.sat.str(), o.az_deg, o.el_deg,
                       o.has_cn0() ? fmt::format("{:.2f}", o.cn0_dbhz) : "", row.x, row.y,
                       std::isnan(row.mask_deg) ? "" : fmt::format("{:.3f}", row.mask_deg),
                       name(row.predicted), o.missing() ? 0 : 1);
  }
}

void write_satellite_table_csv(std::ostream& out, const VisibilityResult& r) {
  out << "sat,epochs,received,observation_rate_pct,below_mask_pct,received_below_mask,"
         "cn0_above_mask_dbhz,cn0_below_mask_dbhz\n";
  for (const SatelliteVisibility& s : r.satellites) {
    const double n = static_cast<double>(s.rows);
    out << fmt::format("{},{},{},{:.1f},{:.1f},{},{},{}\n", s.sat.str(), s.rows, s.received,
                       100.0 * static_cast<double>(s.received) / n,
                       100.0 * static_cast<double>(s.below_mask) / n, s.received_below,
                       mean_or_empty(s.cn0_sum_above, s.cn0_above),
                       mean_or_empty(s.cn0_sum_below, s.cn0_below));
  }
}

}  // namespace umbra::gnss

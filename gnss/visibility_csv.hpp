#pragma once
// The CSV outputs of `umbra visibility` (docs/gnss.md): one row per observation with its mask
// and prediction, and the per-satellite table of seed 003's Table 1.
#include <ostream>

#include "gnss/visibility.hpp"

namespace umbra::gnss {

// gps_week,tow_s,sat,az_deg,el_deg,cn0_dbhz,x,y,mask_deg,predicted,received
void write_visibility_rows_csv(std::ostream& out, const VisibilityResult& result);
// sat,epochs,received,observation_rate_pct,below_mask_pct,received_below_mask,
// cn0_above_mask_dbhz,cn0_below_mask_dbhz
void write_satellite_table_csv(std::ostream& out, const VisibilityResult& result);

}  // namespace umbra::gnss

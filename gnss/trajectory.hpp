#pragma once
// A receiver trajectory (ground truth or a reference solution): positions at GPS times, read
// from a CSV by column names — `tow_s` (and optionally `gps_week`) with either ECEF `x,y,z`
// metres or `lat_deg,lon_deg,height_m` (WGS84, ellipsoidal height) — and linearly interpolated.
#include <filesystem>
#include <optional>
#include <vector>

#include "gnss/geodesy.hpp"
#include "gnss/time.hpp"

namespace umbra::gnss {

class Trajectory {
 public:
  static Trajectory read_csv(const std::filesystem::path& path);
  // Position at t, interpolated between the two samples around it when they are at most
  // max_gap_s apart; nullopt outside the trajectory or across a gap.
  std::optional<Vec3> at(GpsSeconds t, double max_gap_s = 2.0) const;
  std::size_t size() const { return times_.size(); }

 private:
  bool week_known_ = true;  // without a gps_week column times are seconds of week
  std::vector<double> times_;
  std::vector<Vec3> positions_;
};

}  // namespace umbra::gnss

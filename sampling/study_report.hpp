#pragma once
// The sampling study's outputs: the report (text or JSON, with the paper's figures beside), the
// Fig. 16 and Fig. 15 PNGs and the CSVs behind them.
#include <filesystem>
#include <string>
#include <vector>

#include "gnss/satellite.hpp"
#include "sampling/study.hpp"

namespace umbra::sampling {

struct StudyContext {
  std::vector<std::string> nav;
  std::string site;
  double site_lat_deg = 0, site_lon_deg = 0;
  std::vector<gnss::SatId> satellites;  // in the sky table
};

// Writes probability_vs_distance.png/.csv and elevation_histogram.png/.csv into `dir`.
void write_study_outputs(const std::filesystem::path& dir, const StudySettings& settings,
                         const StudyResult& result, const StudyContext& context);
std::string study_json(const StudySettings& settings, const StudyResult& result,
                       const StudyContext& context);
std::string study_text(const StudySettings& settings, const StudyResult& result,
                       const StudyContext& context);

}  // namespace umbra::sampling

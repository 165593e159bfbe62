#pragma once
// Skyplot PNG of an elevation mask, like seed 003's Fig. 6: polar plot, north up, east right,
// zenith at the centre, elevation rings and azimuth ticks labelled, the blocked sky shaded
// under the mask line.
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace umbra::raster {

struct SkyplotStyle {
  int size_px = 640;
  std::string title;
};

// One satellite's track over the sky (seed 003 Fig. 9): received epochs coloured by C/N0,
// missing ones (NaN C/N0) marked in grey.
struct SkyTrackPoint {
  double az_deg = 0, el_deg = 0;
  double cn0_dbhz = 0;  // NaN: missing, or received with no C/N0 recorded
  bool received = true;
};
struct SkyTrack {
  std::string label;  // "G05"
  std::vector<SkyTrackPoint> points;
};

// elevation_deg[k] is the mask at azimuth k * azimuth_step_deg.
void write_skyplot_png(const std::filesystem::path& path, std::span<const float> elevation_deg,
                       double azimuth_step_deg, const SkyplotStyle& style,
                       std::span<const SkyTrack> tracks = {});

}  // namespace umbra::raster

#pragma once
// Skyplot PNG of an elevation mask, like seed 003's Fig. 6: polar plot, north up, east right,
// zenith at the centre, elevation rings and azimuth ticks labelled, the blocked sky shaded
// under the mask line.
#include <filesystem>
#include <span>
#include <string>

namespace umbra::raster {

struct SkyplotStyle {
  int size_px = 640;
  std::string title;
};

// elevation_deg[k] is the mask at azimuth k * azimuth_step_deg.
void write_skyplot_png(const std::filesystem::path& path, std::span<const float> elevation_deg,
                       double azimuth_step_deg, const SkyplotStyle& style);

}  // namespace umbra::raster

#pragma once
// Small line and bar charts as PNG (OpenCV drawing, GDAL's PNG writer): panels on a grid, each
// with axes, ticks, labels and a legend. Enough for the study's figures; not a plotting library.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace umbra::sampling {

struct Series {
  std::string label;
  std::vector<double> x, y;  // NaN y: a gap
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
  bool bars = false;  // bars centred on x, as wide as the x spacing
};

struct Panel {
  std::string title, x_label, y_label;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  std::vector<Series> series;
};

void write_chart_png(const std::filesystem::path& path, const std::string& title,
                     const std::vector<Panel>& panels, int columns);

// A tick step of 1, 2 or 5 times a power of ten giving about `ticks` intervals over span.
double nice_step(double span, int ticks);

}  // namespace umbra::sampling

#pragma once
// A raster rendered as a colour PNG with a legend (colour bar, value range, label). Nodata is
// transparent.
#include <filesystem>
#include <optional>
#include <string>

#include "raster/raster.hpp"

namespace umbra::raster {

struct ColourScale {
  std::string colormap = "viridis";  // viridis, magma, inferno, plasma, turbo, gray
  std::optional<double> min;         // default: the data minimum
  std::optional<double> max;         // default: the data maximum
  std::string label;                 // legend title (e.g. "sky-view factor")
};

void write_colour_png(const std::filesystem::path& path, const Raster<float>& raster,
                      const ColourScale& scale);

}  // namespace umbra::raster

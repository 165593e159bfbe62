#pragma once
// The paper's figures per footprint (`umbra heights --plots DIR`): the composite image with its
// axes, colour bar and the detected edge (Fig. 8) as PNG and as a float GeoTIFF without CRS
// (row 0 the highest bin, as images are shown), and the univariate curves and their gradients
// with the signals' binned means (Fig. 5).
#include <filesystem>
#include <string>

#include "mapping/building_heights.hpp"
#include "mapping/composite_image.hpp"

namespace umbra::mapping {

void write_composite_png(const std::filesystem::path& path, const CompositeImage& image,
                         const std::string& title, double edge_height_m);
void write_composite_geotiff(const std::filesystem::path& path, const CompositeImage& image);
void write_curves_png(const std::filesystem::path& path, const std::string& title,
                      const HeightSamples& samples, const FootprintEstimate& estimate,
                      double step_m);

}  // namespace umbra::mapping

#pragma once
// The paper's composite image of one footprint (seed 000, Sections 2.2 and 3.2, Fig. 8): columns
// are positions along the footprint's perimeter (wrapping round), rows intersection heights
// (row 0 lowest), each pixel the mean C/N0 of the signals that crossed the wall there, by
// normalised convolution (Knutsson & Westin 1993: blurred sums over blurred counts, so empty
// pixels are filled from their neighbours and never count as zeros). Edges: a horizontal
// Gaussian blur (OpenCV, wrapped along the perimeter), then a vertical derivative by a
// Savitzky-Golay filter or a Gaussian derivative; the edge profile is each row's mean
// derivative weighted by the signals behind it (and scaled by the square root of the row's share
// of signals), and the building's height its strongest peak.
#include <vector>

#include "mapping/height_curve.hpp"
#include "mapping/height_samples.hpp"

namespace umbra::mapping {

enum class EdgeDerivative { savitzky_golay, gaussian };

struct CompositeSettings {
  double perimeter_bin_m = 1.0;
  double height_bin_m = 0.5;
  double blur_sigma_m = 5.0;      // horizontal Gaussian, along the perimeter
  double vertical_sigma_m = 0.5;  // the normalised convolution's vertical reach
  EdgeDerivative derivative = EdgeDerivative::savitzky_golay;
  int sg_window = 9;  // in height bins
  int sg_order = 2;
  int sg_derivative = 1;
  double derivative_sigma_m = 1.0;  // the Gaussian derivative's
  void validate() const;
};

struct CompositeImage {
  int rows = 0, cols = 0;
  double low_m = 0;  // the bottom of row 0
  CompositeSettings settings;
  std::vector<float> mean_cn0;    // rows * cols, row-major; NaN where no signal reaches
  std::vector<float> signals;     // the blurred signal count behind each pixel
  std::vector<float> raw_count;   // signals per pixel before any blur
  std::vector<float> derivative;  // d(mean C/N0)/d(height), dB-Hz per m; NaN undefined
  double row_height(int r) const { return low_m + (r + 0.5) * settings.height_bin_m; }
};

// The image over [low, high] m of height; empty (rows == 0) without signals.
CompositeImage composite_image(const HeightSamples& samples, double low_m, double high_m,
                               const CompositeSettings& settings);

// The image over the samples' own height range (bin_samples' 1st..95th percentile), the one
// the edge method uses.
CompositeImage composite_of(const HeightSamples& samples, const CompositeSettings& settings);

// The edge profile (x = row heights) and its peaks.
HeightCurve edge_profile(const CompositeImage& image);

}  // namespace umbra::mapping

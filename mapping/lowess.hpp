#pragma once
// LOWESS (Cleveland 1979) of C/N0 against intersection height, as the paper fits it (span 70 %
// of the data, tricube weights) with Cleveland's robustness iterations (bisquare weights on the
// residuals, 6 median absolute residuals wide), which discount signals blocked by something
// nearer than the footprint. Local fits run on the binned profile (one bin per grid point);
// residuals and robustness weights per signal.
#include "mapping/height_curve.hpp"
#include "mapping/height_samples.hpp"

namespace umbra::mapping {

struct LowessSettings {
  double span = 0.7;  // fraction of the signals in each local fit
  int degree = 1;     // local polynomial degree (1: linear, as Cleveland and statsmodels)
  int robustness_iterations = 3;
  double step_m = 0.25;  // grid and bin spacing
};

// An empty curve when the samples span fewer than degree + 2 bins.
HeightCurve lowess(const HeightSamples& samples, const LowessSettings& settings);

}  // namespace umbra::mapping

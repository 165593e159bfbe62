#pragma once
// What every height estimator returns: its smooth curve of C/N0 against intersection height on
// a grid, the curve's gradient, the gradient's peaks (curve_peaks.hpp) and the height it reads
// from them.
#include <cmath>
#include <vector>

#include "mapping/curve_peaks.hpp"

namespace umbra::mapping {

struct HeightCurve {
  std::vector<double> x, value, gradient;  // the grid, the curve, its derivative (per m)
  std::vector<Peak> peaks;                 // strongest first
  double height_m = NAN;                   // NaN: no edge found
  double inflection_m = NAN;               // a logistic fit's c (its second reading)
  // Set peaks from the gradient and the height from the strongest.
  void find_edges() {
    peaks = gradient_peaks(x, gradient);
    height_m = peaks.empty() ? NAN : peaks.front().height_m;
  }
};

}  // namespace umbra::mapping

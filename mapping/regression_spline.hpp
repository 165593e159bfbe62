#pragma once
// The paper's regression spline: a cubic B-spline fitted by least squares to C/N0 against
// intersection height, with interior knots "spaced on the X-axis at the greater of 5 m and 10 %
// of the data between knots" (seed 000, Section 3.2): walking up the sorted heights, the next
// knot is placed where both at least 5 m and at least a tenth of the signals lie since the last.
#include <vector>

#include "mapping/height_curve.hpp"
#include "mapping/height_samples.hpp"

namespace umbra::mapping {

struct SplineSettings {
  double min_knot_spacing_m = 5.0;
  double min_knot_share = 0.10;
  double step_m = 0.25;
};

// The interior knots for the signals' heights within [low, high].
std::vector<double> spline_knots(std::vector<double> heights, double low, double high,
                                 const SplineSettings& settings);

HeightCurve regression_spline(const HeightSamples& samples, const SplineSettings& settings);

}  // namespace umbra::mapping

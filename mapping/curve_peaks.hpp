#pragma once
// Edges as the maxima of a gradient curve sampled on a height grid: every interior local maximum
// with a positive gradient (C/N0 rising with height: the path clears the roof above it), its
// strength (the gradient, dB-Hz per m) and its width (full width at half its strength), the
// strongest first. A maximum on the grid's first or last point is not an edge: there the
// smoothers' ends swing (the paper's boundary ambiguity).
#include <vector>

namespace umbra::mapping {

struct Peak {
  double height_m = 0, strength = 0, width_m = 0;
};

// `x` ascending, `gradient` per x (NaN: undefined there).
std::vector<Peak> gradient_peaks(const std::vector<double>& x, const std::vector<double>& gradient);

}  // namespace umbra::mapping

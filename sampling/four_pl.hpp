#pragma once
// The four-parameter logistic y = lower + (upper - lower) / (1 + exp(-slope (x - midpoint)))
// fitted by (weighted) least squares with Eigen's Levenberg-Marquardt and its analytic Jacobian:
// the one fitter behind the voxel sensor model's 4PL (C/N0 excess -> P(LOS)) and the building
// heights' 4PL (intersection height -> C/N0, seed 000 eq. 5).
#include <span>

namespace umbra::sampling {

struct FourPl {
  double upper = 1, lower = 0, slope = 1, midpoint = 0;
  double operator()(double x) const;
};

// From `start`; `weight` empty means every point weighs 1. At most `max_evaluations` function
// evaluations (Eigen's default is 400). The result is where the minimiser stopped, unchecked.
FourPl fit_four_pl(std::span<const double> x, std::span<const double> y,
                   std::span<const double> weight, const FourPl& start, int max_evaluations = 400);

}  // namespace umbra::sampling

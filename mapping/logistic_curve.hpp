#pragma once
// The four-parameter logistic of the 3D-mapping paper (seed 000, eq. 5),
//   y = d + (a - d) / (1 + exp(-b (x - c))),
// fitted to C/N0 against intersection height by least squares (sampling::fit_four_pl on the
// binned profile with count weights: the same sum of squares as on the signals) and, for the
// 4PL-B baseline (Lines & Basiri 2021), to P(LOS) labels by bounded binomial maximum likelihood
// (a in (0.5, 1), d in (0, 0.5), b > 0).
#include <optional>

#include "mapping/height_curve.hpp"
#include "mapping/height_samples.hpp"

namespace umbra::mapping {

struct LogisticParameters {
  double a = 0, d = 0, b = 0, c = 0;  // upper and lower asymptote, slope (1/m), inflection (m)
  double operator()(double x) const;
  double slope_at(double x) const;
  // The paper's height with its diffraction correction: c - 1.5 / b.
  double corrected_height() const { return c - 1.5 / b; }
};

// Least squares on the profile's bin means; none when it has fewer than 8 occupied bins or the
// fit does not rise with height (b <= 0: no roof edge).
std::optional<LogisticParameters> fit_logistic_least_squares(const HeightProfile& profile);

// Binomial maximum likelihood: `profile.weighted_sum` holds each bin's sum of P(LOS) labels,
// `profile.count` its trials.
std::optional<LogisticParameters> fit_logistic_binomial(const HeightProfile& profile);

// The fitted curve and its gradient on the profile's grid.
HeightCurve logistic_curve(const LogisticParameters& p, const HeightProfile& profile);

}  // namespace umbra::mapping

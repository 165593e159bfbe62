#pragma once
// Logistic regression of a binary outcome on one covariate, log-odds = intercept + slope * x,
// fitted by maximum likelihood (Newton-Raphson) on grouped rows, with 95 % Wald intervals from
// the inverse Fisher information. Grouping is exact: rows sharing x (all signals of one
// observer-epoch) add their successes and trials.
#include <array>
#include <cstdint>
#include <span>

namespace umbra::sampling {

struct BinomialRow {
  double x = 0;
  std::uint32_t successes = 0;
  std::uint32_t trials = 0;
};

struct LogisticFit {
  double intercept = 0, slope = 0;
  std::array<double, 2> intercept_ci{}, slope_ci{};  // 95 %
  int iterations = 0;
  std::uint64_t observations = 0;  // trials in all
};

// Throws umbra::Error when the data cannot identify both coefficients (no spread in x, all
// outcomes equal) or Newton does not converge.
LogisticFit fit_logistic(std::span<const BinomialRow> rows);

}  // namespace umbra::sampling

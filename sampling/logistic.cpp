#include "sampling/logistic.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "core/error.hpp"

namespace umbra::sampling {

LogisticFit fit_logistic(std::span<const BinomialRow> rows) {
  LogisticFit fit;
  std::uint64_t successes = 0;
  for (const BinomialRow& r : rows) {
    fit.observations += r.trials;
    successes += r.successes;
  }
  if (fit.observations == 0 || successes == 0 || successes == fit.observations)
    fail("logistic regression: the outcome never varies ({} of {} observations)", successes,
         fit.observations);
  Eigen::Vector2d beta(std::log(static_cast<double>(successes) / (fit.observations - successes)),
                       0.0);
  Eigen::Matrix2d information;
  for (fit.iterations = 1; fit.iterations <= 50; ++fit.iterations) {
    Eigen::Vector2d score = Eigen::Vector2d::Zero();
    information.setZero();
    for (const BinomialRow& r : rows) {
      if (r.trials == 0) continue;
      const double p = 1.0 / (1.0 + std::exp(-(beta[0] + beta[1] * r.x)));
      const double residual = r.successes - r.trials * p;
      const double w = r.trials * p * (1.0 - p);
      score += residual * Eigen::Vector2d(1.0, r.x);
      information(0, 0) += w;
      information(0, 1) += w * r.x;
      information(1, 1) += w * r.x * r.x;
    }
    information(1, 0) = information(0, 1);
    if (std::abs(information.determinant()) <= 1e-12 * information(0, 0) * information(1, 1))
      fail("logistic regression: the covariate does not vary enough to fit a slope");
    const Eigen::Vector2d step = information.ldlt().solve(score);
    beta += step;
    if (step.cwiseAbs().maxCoeff() < 1e-10) break;
  }
  if (fit.iterations > 50) fail("logistic regression: Newton did not converge in 50 steps");
  const Eigen::Matrix2d covariance = information.inverse();
  constexpr double z = 1.959963984540054;  // two-sided 95 % normal quantile
  fit.intercept = beta[0];
  fit.slope = beta[1];
  const double se0 = std::sqrt(covariance(0, 0)), se1 = std::sqrt(covariance(1, 1));
  fit.intercept_ci = {beta[0] - z * se0, beta[0] + z * se0};
  fit.slope_ci = {beta[1] - z * se1, beta[1] + z * se1};
  return fit;
}

}  // namespace umbra::sampling

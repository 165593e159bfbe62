#include "sampling/four_pl.hpp"

#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>

namespace umbra::sampling {
namespace {

double value(const Eigen::VectorXd& p, double x) {
  return p[1] + (p[0] - p[1]) / (1.0 + std::exp(-p[2] * (x - p[3])));
}

// Residuals sqrt(w) (y - 4PL(x)); parameters upper, lower, slope, midpoint.
struct Residuals {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  std::span<const double> x, y, w;
  double root_weight(std::size_t i) const { return w.empty() ? 1.0 : std::sqrt(w[i]); }
  int inputs() const { return 4; }
  int values() const { return static_cast<int>(x.size()); }
  int operator()(const Eigen::VectorXd& p, Eigen::VectorXd& r) const {
    for (std::size_t i = 0; i < x.size(); ++i)
      r[static_cast<Eigen::Index>(i)] = root_weight(i) * (y[i] - value(p, x[i]));
    return 0;
  }
  int df(const Eigen::VectorXd& p, Eigen::MatrixXd& j) const {
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double e = std::exp(-p[2] * (x[i] - p[3])), s = 1.0 / (1.0 + e);
      const double q = root_weight(i);
      const auto row = static_cast<Eigen::Index>(i);
      j(row, 0) = -q * s;
      j(row, 1) = -q * (1.0 - s);
      const double ds = q * (p[0] - p[1]) * s * s * e;  // d4PL / d(slope * (x - mid))
      j(row, 2) = -ds * (x[i] - p[3]);
      j(row, 3) = ds * p[2];
    }
    return 0;
  }
};

}  // namespace

double FourPl::operator()(double x) const {
  return lower + (upper - lower) / (1.0 + std::exp(-slope * (x - midpoint)));
}

FourPl fit_four_pl(std::span<const double> x, std::span<const double> y,
                   std::span<const double> weight, const FourPl& start, int max_evaluations) {
  Eigen::VectorXd p(4);
  p << start.upper, start.lower, start.slope, start.midpoint;
  Residuals functor{x, y, weight};
  Eigen::LevenbergMarquardt<Residuals> lm(functor);
  lm.parameters.maxfev = max_evaluations;
  lm.minimize(p);
  return {p[0], p[1], p[2], p[3]};
}

}  // namespace umbra::sampling

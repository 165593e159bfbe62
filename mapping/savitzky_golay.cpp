#include "mapping/savitzky_golay.hpp"

#include <Eigen/Dense>

#include "core/error.hpp"

namespace umbra::mapping {

std::vector<double> savitzky_golay_coefficients(int window, int order, int derivative) {
  if (window < 3 || window % 2 == 0 || window > 201)
    fail("Savitzky-Golay window {} must be odd and in 3..201", window);
  if (order < 0 || order >= window)
    fail("Savitzky-Golay order {} must be in 0..{}", order, window - 1);
  if (derivative < 0 || derivative > order)
    fail("Savitzky-Golay derivative {} must be in 0..{} (the order)", derivative, order);
  const int m = window / 2;
  Eigen::MatrixXd a(window, order + 1);
  for (int j = -m; j <= m; ++j) {
    double p = 1;
    for (int k = 0; k <= order; ++k, p *= j) a(j + m, k) = p;
  }
  // The least-squares fit's coefficient k is row k of (A^T A)^-1 A^T; the derivative d at 0 is
  // d! times coefficient d.
  const Eigen::MatrixXd pseudo = (a.transpose() * a).ldlt().solve(a.transpose());
  double factorial = 1;
  for (int k = 2; k <= derivative; ++k) factorial *= k;
  std::vector<double> c(static_cast<std::size_t>(window));
  for (int j = 0; j < window; ++j)
    c[static_cast<std::size_t>(j)] = factorial * pseudo(derivative, j);
  return c;
}

}  // namespace umbra::mapping

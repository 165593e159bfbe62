#include "mapping/regression_spline.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace umbra::mapping {
namespace {

// Cox-de Boor: the values of every B-spline of `degree` on `knots` at x (x in [front, back]).
std::vector<double> basis(const std::vector<double>& t, int degree, double x) {
  const std::size_t n = t.size() - static_cast<std::size_t>(degree) - 1;
  std::vector<double> b(t.size() - 1, 0.0);
  // The span holding x (the last non-empty one at the right end).
  std::size_t span = 0;
  for (std::size_t i = 0; i + 1 < t.size(); ++i)
    if (t[i] <= x && x < t[i + 1]) span = i;
  if (x >= t.back())
    for (std::size_t i = t.size() - 1; i-- > 0;)
      if (t[i] < t[i + 1]) {
        span = i;
        break;
      }
  b[span] = 1.0;
  for (int k = 1; k <= degree; ++k)
    for (std::size_t i = 0; i + static_cast<std::size_t>(k) + 1 < t.size(); ++i) {
      double v = 0;
      const double l = t[i + k] - t[i], r = t[i + k + 1] - t[i + 1];
      if (l > 0) v += (x - t[i]) / l * b[i];
      if (r > 0) v += (t[i + k + 1] - x) / r * b[i + 1];
      b[i] = v;
    }
  b.resize(n);
  return b;
}

}  // namespace

std::vector<double> spline_knots(std::vector<double> h, double low, double high,
                                 const SplineSettings& settings) {
  std::erase_if(h, [&](double v) { return v < low || v > high; });
  std::sort(h.begin(), h.end());
  std::vector<double> knots;
  const double share = settings.min_knot_share * static_cast<double>(h.size());
  double last = low;
  std::size_t since = 0;
  for (const double v : h) {
    ++since;
    if (v - last >= settings.min_knot_spacing_m && static_cast<double>(since) >= share &&
        high - v >= settings.min_knot_spacing_m) {
      knots.push_back(v);
      last = v;
      since = 0;
    }
  }
  return knots;
}

HeightCurve regression_spline(const HeightSamples& s, const SplineSettings& settings) {
  HeightCurve curve;
  const HeightProfile p = bin_samples(s, settings.step_m);
  if (p.bins() < 8) return curve;
  const double low = p.centre(0), high = p.centre(p.bins() - 1);
  std::vector<double> t(4, low);
  for (const double k : spline_knots(s.height_m, low, high, settings)) t.push_back(k);
  t.insert(t.end(), 4, high);
  const std::size_t n = t.size() - 4;
  Eigen::MatrixXd a =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(p.bins()), static_cast<Eigen::Index>(n));
  Eigen::VectorXd y = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p.bins()));
  std::size_t occupied = 0;
  for (std::size_t b = 0; b < p.bins(); ++b) {
    if (p.count[b] <= 0) continue;
    ++occupied;
    const double w = std::sqrt(p.count[b]);
    const std::vector<double> row = basis(t, 3, p.centre(b));
    for (std::size_t j = 0; j < n; ++j)
      a(static_cast<Eigen::Index>(b), static_cast<Eigen::Index>(j)) = w * row[j];
    y[static_cast<Eigen::Index>(b)] = w * p.weighted_sum[b] / p.weight[b];
  }
  if (occupied < n + 2) return curve;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  if (qr.rank() < static_cast<Eigen::Index>(n)) return curve;
  const Eigen::VectorXd coef = qr.solve(y);
  // Its derivative: a quadratic B-spline on the inner knots (de Boor).
  std::vector<double> dcoef(n - 1);
  for (std::size_t i = 0; i + 1 < n; ++i)
    dcoef[i] = 3.0 * (coef[static_cast<Eigen::Index>(i + 1)] - coef[static_cast<Eigen::Index>(i)]) /
               (t[i + 4] - t[i + 1]);
  const std::vector<double> inner(t.begin() + 1, t.end() - 1);
  for (std::size_t b = 0; b < p.bins(); ++b) {
    const double x = p.centre(b);
    const std::vector<double> v = basis(t, 3, x), d = basis(inner, 2, x);
    double value = 0, slope = 0;
    for (std::size_t j = 0; j < n; ++j) value += coef[static_cast<Eigen::Index>(j)] * v[j];
    for (std::size_t j = 0; j + 1 < n; ++j) slope += dcoef[j] * d[j];
    curve.x.push_back(x);
    curve.value.push_back(value);
    curve.gradient.push_back(slope);
  }
  curve.find_edges();
  return curve;
}

}  // namespace umbra::mapping

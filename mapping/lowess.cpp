#include "mapping/lowess.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace umbra::mapping {
namespace {

// Stack-allocated: at most a cubic's four terms.
using Matrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
using Vector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1>;

double tricube(double u) {
  u = std::abs(u);
  if (u >= 1) return 0;
  const double v = 1 - u * u * u;
  return v * v * v;
}

// The curve's value at h (linear between grid points, the ends held).
double interpolate(const HeightCurve& c, const HeightProfile& p, double h) {
  const double f = (h - p.centre(0)) / p.step;
  if (f <= 0) return c.value.front();
  const auto k = static_cast<std::size_t>(f);
  if (k + 1 >= c.value.size()) return c.value.back();
  const double t = f - static_cast<double>(k);
  return c.value[k] + t * (c.value[k + 1] - c.value[k]);
}

}  // namespace

HeightCurve lowess(const HeightSamples& s, const LowessSettings& settings) {
  HeightCurve curve;
  std::vector<double> robustness(s.size(), 1.0);
  HeightProfile p = bin_samples(s, settings.step_m);
  const std::size_t bins = p.bins();
  std::size_t occupied = 0;
  for (const double c : p.count) occupied += c > 0;
  if (occupied < static_cast<std::size_t>(settings.degree + 2)) return curve;
  double total = 0;
  for (const double c : p.count) total += c;
  const double wanted = std::max(1.0, std::ceil(settings.span * total));
  const int terms = settings.degree + 1;
  for (int iteration = 0; iteration <= settings.robustness_iterations; ++iteration) {
    if (iteration > 0) rebin(p, s.height_m, s.cn0_dbhz, &robustness);
    curve.x.assign(bins, 0.0);
    curve.value.assign(bins, NAN);
    curve.gradient.assign(bins, NAN);
    for (std::size_t k = 0; k < bins; ++k) {
      // The nearest bins holding `wanted` signals (counts, not robustness weights, as Cleveland).
      std::size_t lo = k, hi = k;
      double inside = p.count[k];
      while (inside < wanted && (lo > 0 || hi + 1 < bins)) {
        if (lo > 0) inside += p.count[--lo];
        if (hi + 1 < bins) inside += p.count[++hi];
      }
      const double radius = (static_cast<double>(std::max(k - lo, hi - k)) + 1.0) * p.step;
      Matrix normal = Matrix::Zero(terms, terms);
      Vector rhs = Vector::Zero(terms);
      for (std::size_t b = lo; b <= hi; ++b) {
        if (p.weight[b] <= 0) continue;
        const double dx = p.centre(b) - p.centre(k);
        const double w = p.weight[b] * tricube(dx / radius);
        if (w <= 0) continue;
        const double mean = p.weighted_sum[b] / p.weight[b];
        double pi = 1;
        Vector basis(terms);
        for (int t = 0; t < terms; ++t, pi *= dx) basis[t] = pi;
        normal += w * basis * basis.transpose();
        rhs += w * mean * basis;
      }
      curve.x[k] = p.centre(k);
      const Eigen::FullPivLU<Matrix> lu(normal);
      if (lu.rank() < terms) continue;
      const Vector beta = lu.solve(rhs);
      curve.value[k] = beta[0];
      curve.gradient[k] = terms > 1 ? beta[1] : 0.0;
    }
    if (iteration == settings.robustness_iterations) break;
    // Hold undefined grid points at their neighbours' values for the residuals.
    double last = NAN;
    for (double& v : curve.value) last = std::isnan(v) ? last : v, v = std::isnan(v) ? last : v;
    std::vector<double> residual(s.size());
    for (std::size_t i = 0; i < s.size(); ++i)
      residual[i] = std::abs(s.cn0_dbhz[i] - interpolate(curve, p, s.height_m[i]));
    std::vector<double> sorted = residual;
    std::nth_element(sorted.begin(),
                     sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double mad = sorted[sorted.size() / 2];
    if (!(mad > 0)) break;  // a perfect fit: nothing to discount
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double u = residual[i] / (6.0 * mad);
      robustness[i] = u < 1 ? (1 - u * u) * (1 - u * u) : 0.0;
    }
  }
  curve.find_edges();
  return curve;
}

}  // namespace umbra::mapping

#include "mapping/logistic_curve.hpp"

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "sampling/four_pl.hpp"

namespace umbra::mapping {
namespace {

struct Bin {
  double x, y, w;
};

std::vector<Bin> occupied(const HeightProfile& p, bool means) {
  std::vector<Bin> bins;
  for (std::size_t b = 0; b < p.bins(); ++b)
    if (p.count[b] > 0)
      bins.push_back(
          {p.centre(b), means ? p.weighted_sum[b] / p.weight[b] : p.weighted_sum[b], p.count[b]});
  return bins;
}

double logistic(double z) { return 1.0 / (1.0 + std::exp(-z)); }

// Bounded parameters through smooth maps: a = 0.5 + 0.5 sigma(u0), d = 0.5 sigma(u1),
// b = exp(u2), c = u3. Residuals: the square roots of each bin's binomial deviance, so the sum
// of squares is the deviance, minimised where the likelihood is largest.
LogisticParameters bounded(const Eigen::VectorXd& u) {
  return {0.5 + 0.5 * logistic(u[0]), 0.5 * logistic(u[1]), std::exp(std::clamp(u[2], -20.0, 5.0)),
          u[3]};
}

struct Binomial {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };
  const std::vector<Bin>* bins;
  int inputs() const { return 4; }
  int values() const { return static_cast<int>(bins->size()); }
  int operator()(const Eigen::VectorXd& u, Eigen::VectorXd& r) const {
    const LogisticParameters p = bounded(u);
    for (std::size_t i = 0; i < bins->size(); ++i) {
      const Bin& bin = (*bins)[i];
      const double q = std::clamp(p(bin.x), 1e-12, 1.0 - 1e-12);
      const double f = std::clamp(bin.y / bin.w, 0.0, 1.0);
      double dev = 0;
      if (f > 0) dev += f * std::log(f / q);
      if (f < 1) dev += (1.0 - f) * std::log((1.0 - f) / (1.0 - q));
      r[static_cast<Eigen::Index>(i)] = std::sqrt(2.0 * bin.w * std::max(0.0, dev) + 1e-12);
    }
    return 0;
  }
};

double weighted_sse(const std::vector<Bin>& bins, const LogisticParameters& p) {
  double s = 0;
  for (const Bin& b : bins) s += b.w * (b.y - p(b.x)) * (b.y - p(b.x));
  return s;
}

}  // namespace

double LogisticParameters::operator()(double x) const {
  return d + (a - d) * logistic(b * (x - c));
}
double LogisticParameters::slope_at(double x) const {
  const double s = logistic(b * (x - c));
  return (a - d) * b * s * (1.0 - s);
}

std::optional<LogisticParameters> fit_logistic_least_squares(const HeightProfile& profile) {
  const std::vector<Bin> bins = occupied(profile, true);
  if (bins.size() < 8) return std::nullopt;
  double ylo = bins.front().y, yhi = bins.front().y;
  for (const Bin& b : bins) ylo = std::min(ylo, b.y), yhi = std::max(yhi, b.y);
  const double x0 = bins.front().x, x1 = bins.back().x, span = std::max(x1 - x0, 1.0);
  std::optional<LogisticParameters> best;
  double best_sse = std::numeric_limits<double>::infinity();
  // Several starting inflections: least squares has local minima where the data are uneven.
  std::vector<double> x, y, w;
  for (const Bin& b : bins) x.push_back(b.x), y.push_back(b.y), w.push_back(b.w);
  for (const double f : {0.25, 0.5, 0.75}) {
    const sampling::FourPl p =
        sampling::fit_four_pl(x, y, w, {yhi, ylo, 8.0 / span, x0 + f * span}, 200);
    LogisticParameters q{p.upper, p.lower, p.slope, p.midpoint};
    if (q.b < 0) q = {q.d, q.a, -q.b, q.c};  // the same curve, named the other way round
    if (!std::isfinite(q.c) || !(q.a > q.d) || q.b <= 0) continue;
    const double sse = weighted_sse(bins, q);
    if (sse < best_sse) best_sse = sse, best = q;
  }
  if (best && (best->c < x0 - span || best->c > x1 + span)) return std::nullopt;
  return best;
}

std::optional<LogisticParameters> fit_logistic_binomial(const HeightProfile& profile) {
  const std::vector<Bin> bins = occupied(profile, false);
  if (bins.size() < 8) return std::nullopt;
  const double x0 = bins.front().x, x1 = bins.back().x, span = std::max(x1 - x0, 1.0);
  std::optional<LogisticParameters> best;
  double best_dev = std::numeric_limits<double>::infinity();
  for (const double f : {0.2, 0.4, 0.6, 0.8}) {
    Eigen::VectorXd u(4);
    u << 2.0, -2.0, std::log(8.0 / span), x0 + f * span;
    Binomial functor{&bins};
    Eigen::NumericalDiff<Binomial> numeric(functor);
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<Binomial>> lm(numeric);
    lm.parameters.maxfev = 600;
    lm.minimize(u);
    Eigen::VectorXd r(static_cast<Eigen::Index>(bins.size()));
    functor(u, r);
    const double dev = r.squaredNorm();
    if (std::isfinite(dev) && dev < best_dev && std::isfinite(u[3]))
      best_dev = dev, best = bounded(u);
  }
  if (best && (best->c < x0 - span || best->c > x1 + span)) return std::nullopt;
  return best;
}

HeightCurve logistic_curve(const LogisticParameters& p, const HeightProfile& profile) {
  HeightCurve c;
  for (std::size_t b = 0; b < profile.bins(); ++b) {
    const double x = profile.centre(b);
    c.x.push_back(x);
    c.value.push_back(p(x));
    c.gradient.push_back(p.slope_at(x));
  }
  c.peaks = gradient_peaks(c.x, c.gradient);
  c.height_m = p.corrected_height();
  return c;
}

}  // namespace umbra::mapping

#include "mapping/height_samples.hpp"

#include <algorithm>
#include <cmath>

#include "core/counter_rng.hpp"

namespace umbra::mapping {

HeightProfile bin_samples(const HeightSamples& s, double step) {
  HeightProfile p;
  p.step = step;
  if (s.size() == 0) return p;
  std::vector<double> sorted = s.height_m;
  const auto quantile = [&](double q) {
    const std::size_t k = static_cast<std::size_t>(q * static_cast<double>(sorted.size() - 1));
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
    return sorted[k];
  };
  const double low = quantile(0.01), high = quantile(0.95);
  p.low = std::floor(low / step) * step;
  const auto bins = static_cast<std::size_t>(std::max(1.0, std::ceil((high - p.low) / step)));
  p.count.assign(bins, 0.0);
  rebin(p, s.height_m, s.cn0_dbhz, nullptr);
  return p;
}

void rebin(HeightProfile& p, const std::vector<double>& heights, const std::vector<double>& values,
           const std::vector<double>* weights) {
  const std::size_t bins = p.bins();
  std::fill(p.count.begin(), p.count.end(), 0.0);
  p.weight.assign(bins, 0.0);
  p.weighted_sum.assign(bins, 0.0);
  for (std::size_t i = 0; i < heights.size(); ++i) {
    const double b = std::floor((heights[i] - p.low) / p.step);
    if (b < 0 || b >= static_cast<double>(bins)) continue;
    const auto k = static_cast<std::size_t>(b);
    const double w = weights ? (*weights)[i] : 1.0;
    p.count[k] += 1.0;
    p.weight[k] += w;
    p.weighted_sum[k] += w * values[i];
  }
}

HeightSamples resample(const HeightSamples& s, std::uint64_t seed, std::uint64_t footprint,
                       std::uint64_t replicate) {
  const CounterRng rng(seed);
  HeightSamples r;
  r.perimeter_length_m = s.perimeter_length_m;
  const std::size_t n = s.size();
  r.height_m.resize(n);
  r.cn0_dbhz.resize(n);
  r.perimeter_m.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto k =
        std::min(n - 1, static_cast<std::size_t>(rng.uniform(17, footprint, replicate, i) *
                                                 static_cast<double>(n)));
    r.height_m[i] = s.height_m[k];
    r.cn0_dbhz[i] = s.cn0_dbhz[k];
    r.perimeter_m[i] = s.perimeter_m[k];
  }
  return r;
}

}  // namespace umbra::mapping

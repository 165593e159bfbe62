#pragma once
// The evidence of one footprint: the signals whose path enters it, as (intersection height,
// C/N0, perimeter position), and the same pairs binned on a height grid for the univariate
// estimators (a bin's mean C/N0 weighted by its count is exactly the least-squares weight of its
// signals when they share the bin's height).
#include <cstdint>
#include <vector>

namespace umbra::mapping {

struct HeightSamples {
  std::vector<double> height_m;     // intersection height z_rx + d tan(el)
  std::vector<double> cn0_dbhz;     // measured, or imputed for a missing signal
  std::vector<double> perimeter_m;  // where the path crosses the wall, along the perimeter
  double perimeter_length_m = 0;
  std::size_t size() const { return height_m.size(); }
};

// Bins of `step` metres from `low`: count, weight (a robustness weight sum) and weighted C/N0.
struct HeightProfile {
  double low = 0, step = 0.25;
  std::vector<double> count, weight, weighted_sum;
  std::size_t bins() const { return count.size(); }
  double centre(std::size_t b) const { return low + (static_cast<double>(b) + 0.5) * step; }
};

// The grid over the 1st..95th percentile of the heights (the sparse high tail makes every
// smoother's end swing, and the strongest gradient would often be there), `step` metres per bin;
// every signal weighing 1.
HeightProfile bin_samples(const HeightSamples& s, double step);

// The same grid filled again: `values` per height (C/N0, or P(LOS) labels), each weighted by
// `weights` (robustness weights) or 1.
void rebin(HeightProfile& profile, const std::vector<double>& heights,
           const std::vector<double>& values, const std::vector<double>* weights);

// A resample with replacement, drawn by key (seed, footprint, replicate): the same at any
// thread count.
HeightSamples resample(const HeightSamples& s, std::uint64_t seed, std::uint64_t footprint,
                       std::uint64_t replicate);

}  // namespace umbra::mapping

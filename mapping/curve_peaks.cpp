#include "mapping/curve_peaks.hpp"

#include <algorithm>
#include <cmath>

namespace umbra::mapping {

std::vector<Peak> gradient_peaks(const std::vector<double>& x, const std::vector<double>& g) {
  std::vector<Peak> peaks;
  const std::size_t n = std::min(x.size(), g.size());
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (!(g[i] > 0) || !(g[i] > g[i - 1]) || !(g[i] >= g[i + 1])) continue;
    // A plateau: its centre.
    std::size_t j = i;
    while (j + 1 < n && g[j + 1] == g[i]) ++j;
    if (j + 1 >= n) continue;
    const std::size_t c = (i + j) / 2;
    const double half = 0.5 * g[c];
    const auto crossing = [&](std::size_t from, int dir) {
      std::size_t k = from;
      while (true) {
        const std::size_t next = dir > 0 ? k + 1 : k - 1;
        if ((dir > 0 && next >= n) || (dir < 0 && k == 0) || !(g[next] > half)) {
          if ((dir > 0 && next >= n) || (dir < 0 && k == 0) || std::isnan(g[next])) return x[k];
          const double f = (g[k] - half) / (g[k] - g[next]);
          return x[k] + f * (x[next] - x[k]);
        }
        k = next;
      }
    };
    peaks.push_back({0.5 * (x[i] + x[j]), g[c], crossing(j, +1) - crossing(i, -1)});
    i = j;
  }
  std::stable_sort(peaks.begin(), peaks.end(),
                   [](const Peak& a, const Peak& b) { return a.strength > b.strength; });
  return peaks;
}

}  // namespace umbra::mapping

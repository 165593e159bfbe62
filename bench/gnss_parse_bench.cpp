// Parse time of a RINEX observation file and its navigation files (the GNSS issue's target:
// the 5 Hz, 283 s Berlin recording plus its nav in < 0.2 s), best of 5 runs.
//   gnss_parse_bench OBS NAV...
#include <algorithm>
#include <chrono>
#include <cstdio>

#include "gnss/rinex_nav.hpp"
#include "gnss/rinex_obs.hpp"

int main(int argc, char** argv) {
  using namespace umbra::gnss;
  if (argc < 3) {
    std::fprintf(stderr, "usage: gnss_parse_bench OBS NAV...\n");
    return 2;
  }
  double best = 1e9;
  std::size_t epochs = 0, signals = 0, records = 0;
  for (int run = 0; run < 5; ++run) {
    const auto start = std::chrono::steady_clock::now();
    epochs = signals = records = 0;
    RinexObsReader reader(argv[1]);
    ObsEpoch e;
    while (reader.next(e)) {
      ++epochs;
      signals += e.sats.size();
    }
    for (int i = 2; i < argc; ++i) {
      const NavFile nav = read_rinex_nav(argv[i]);
      records += nav.kepler.size() + nav.glonass.size();
    }
    best = std::min(
        best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::printf("%zu epochs, %zu satellite observations, %zu nav records: best of 5 %.3f s\n", epochs,
              signals, records, best);
  return 0;
}

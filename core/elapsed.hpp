#pragma once
// Wall time of a stage, for the --json summaries' "seconds".
#include <chrono>

namespace umbra {

using SteadyClock = std::chrono::steady_clock;
inline double seconds_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

}  // namespace umbra

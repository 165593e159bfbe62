#pragma once
// The SEM settings flags shared by every command that runs the SEM kernel (sem, bench), so that
// their names, defaults and help stay one.
#include <CLI/CLI.hpp>
#include <limits>
#include <string>

#include "kernels/sem_settings.hpp"

namespace umbra::cli {

struct SemFlags {
  double azimuth_step = 1.0;
  double max_distance = std::numeric_limits<double>::infinity();
  double observer_height = 0.0;
  std::string method = "pyramid";

  // Validated settings (throws umbra::Error naming the flag).
  kernels::SemSettings settings() const;
};

// --azimuth-step, --max-distance, --observer-height, --method.
void add_sem_flags(CLI::App* cmd, SemFlags& flags);

}  // namespace umbra::cli

#include "cli/sem_flags.hpp"

#include <limits>

#include "cli/number_checks.hpp"

namespace umbra::cli {

kernels::SemSettings SemFlags::settings() const {
  kernels::SemSettings s;
  s.azimuth_step_deg = azimuth_step;
  s.max_distance_m = max_distance;
  s.observer_height_m = observer_height;
  s.method = kernels::parse_sem_method(method);
  s.validate();
  return s;
}

void add_sem_flags(CLI::App* cmd, SemFlags& flags) {
  cmd->add_option("--azimuth-step", flags.azimuth_step, "Azimuth step in degrees; must divide 360")
      ->capture_default_str()
      ->check(finite_in(kernels::kMinAzimuthStepDeg, 360, "deg"));
  cmd->add_option("--max-distance", flags.max_distance,
                  "Horizontal search radius in metres (default: to the DSM edge). Bulk memory "
                  "is bounded by the tile plus this halo")
      ->check(finite_in(0.001, std::numeric_limits<double>::max(), "m"));
  cmd->add_option("--observer-height", flags.observer_height,
                  "Observer (antenna) height above the DSM surface in metres")
      ->capture_default_str()
      ->check(finite_in(-10000, 10000, "m"));
  cmd->add_option("--method", flags.method,
                  "naive: march every checkpoint; pyramid: the same result, skipping what a "
                  "max-height pyramid proves cannot raise the mask; sweep: convex-hull sweep "
                  "(Dozier 1981), O(1) per cell and azimuth, slightly different sampling (median "
                  "0.02 deg from the march, but degrees where the masking cell is a few cells "
                  "away), to the DSM edge only, cpu backend only. The sweep pays for bulk runs "
                  "with rays to the edge over many azimuths (Bilbao 1359^2, 360 azimuths: 55-60 "
                  "% of the pyramid's time); it sweeps strips of rows that fit --memory, 4 "
                  "bytes per cell of a row and azimuth (Bilbao at 360 azimuths: 2 MB a row; "
                  "docs/sem.md). The default stays "
                  "the pyramid: the march's own sampling, and any --max-distance")
      ->check(CLI::IsMember({"naive", "pyramid", "sweep"}))
      ->capture_default_str();
}

}  // namespace umbra::cli

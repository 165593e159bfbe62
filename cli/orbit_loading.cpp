#include "cli/orbit_loading.hpp"

#include "core/error.hpp"
#include "core/log.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/sp3.hpp"

namespace umbra::cli {

std::unique_ptr<gnss::OrbitSource> load_orbits(const std::vector<std::string>& nav,
                                               const std::string& sp3, const char* command) {
  if (!sp3.empty() && nav.empty()) return std::make_unique<gnss::Sp3>(gnss::Sp3::read(sp3));
  if (nav.empty())
    fail("{}: give the orbits with --nav NAV (RINEX navigation) or --sp3 SP3", command);
  auto orbits = std::make_unique<gnss::BroadcastOrbits>();
  for (const std::string& path : nav) {
    const gnss::NavFile file = gnss::read_rinex_nav(path);
    for (const auto& [system, count] : file.skipped)
      log::info("{}: skipped {} {} records", path, count, system);
    orbits->add(file);
  }
  orbits->finish();
  for (const auto& [reason, count] : orbits->dropped())
    log::info("orbits: dropped {} records: {}", count, reason);
  if (!sp3.empty()) {
    log::info("orbits: {} first, broadcast ones where it has no epochs", sp3);
    return std::make_unique<gnss::OrbitsWithFallback>(
        std::make_unique<gnss::Sp3>(gnss::Sp3::read(sp3)), std::move(orbits));
  }
  return orbits;
}

}  // namespace umbra::cli

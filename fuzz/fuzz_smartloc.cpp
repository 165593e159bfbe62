#include <filesystem>

#include "fuzz/fuzz_input.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/smartloc.hpp"

namespace {
// The bundled GPS orbits of the sample's day when run from the repository root (scripts/fuzz.sh),
// so that rows reach the epoch emitter; none elsewhere.
const umbra::gnss::BroadcastOrbits& orbits() {
  static const umbra::gnss::BroadcastOrbits o = [] {
    umbra::gnss::BroadcastOrbits b;
    const std::filesystem::path nav = "data/gnss/smartloc_berlin/brdc1580.16n";
    if (std::filesystem::exists(nav)) b.add(umbra::gnss::read_rinex_nav(nav));
    b.finish();
    return b;
  }();
  return o;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return umbra::fuzz::run(data, size, ".csv", [](const auto& path) {
    if (!umbra::gnss::is_smartloc_raw(path)) return;
    umbra::gnss::NlosFlags flags;
    umbra::gnss::observations_from_smartloc(
        path, orbits(), {}, [](const umbra::gnss::Observation&) {}, &flags);
  });
}

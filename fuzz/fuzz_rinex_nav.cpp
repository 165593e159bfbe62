#include "fuzz/fuzz_input.hpp"
#include "gnss/orbits.hpp"
#include "gnss/rinex_nav.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return umbra::fuzz::run(data, size, ".rnx", [](const auto& path) {
    umbra::gnss::BroadcastOrbits orbits;
    orbits.add(umbra::gnss::read_rinex_nav(path));
    orbits.finish();
  });
}

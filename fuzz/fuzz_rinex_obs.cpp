#include "fuzz/fuzz_input.hpp"
#include "gnss/rinex_obs.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return umbra::fuzz::run(data, size, ".obs", [](const auto& path) {
    umbra::gnss::RinexObsReader reader(path);
    umbra::gnss::ObsEpoch epoch;
    while (reader.next(epoch)) {
    }
  });
}

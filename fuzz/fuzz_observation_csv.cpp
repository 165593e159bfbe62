#include "fuzz/fuzz_input.hpp"
#include "gnss/observation_binary.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return umbra::fuzz::run(data, size, ".csv", [](const auto& path) {
    (void)umbra::gnss::read_observation_table(path);
  });
}

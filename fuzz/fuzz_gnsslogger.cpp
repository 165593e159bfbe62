#include "fuzz/fuzz_input.hpp"
#include "gnss/gnsslogger.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return umbra::fuzz::run(data, size, ".txt", [](const auto& path) {
    const auto log = umbra::gnss::read_gnsslogger(path);
    for (const auto& r : log.raw) (void)r.gps_time();
  });
}

#include "fuzz/fuzz_input.hpp"
#include "gnss/sp3.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return umbra::fuzz::run(data, size, ".sp3", [](const auto& path) {
    const auto sp3 = umbra::gnss::Sp3::read(path);
    for (const auto& sat : sp3.satellites())
      (void)sp3.position(sat, 0.5 * (sp3.epochs().front() + sp3.epochs().back()));
  });
}

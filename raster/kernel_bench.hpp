#pragma once
// The benchmark harness behind `umbra bench`: for each kernel family (kernels/kernel_family.hpp)
// a bench that times it on one backend, sized by a time budget or fixed, with a checksum of
// the outputs over a part every backend computes alike (the parity column).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kernels/backend.hpp"
#include "raster/raster.hpp"

namespace umbra::raster {

struct BenchBudget {
  std::optional<std::int64_t> items;  // a fixed size (0: all); none: sized by `seconds`
  double seconds = 10.0;              // per family and backend, warm-up and timed runs together
  int repeat = 3;
  int warmup = 1;
};

struct BenchMeasurement {
  std::string family, backend, device;
  std::size_t items = 0;        // the size timed
  double work = 0;              // work units of one run (cell-azimuths for SEM)
  std::vector<double> seconds;  // timed runs
  std::uint64_t checksum = 0;   // FNV-1a of the outputs of the first checked() items
};

class FamilyBench {
 public:
  virtual ~FamilyBench() = default;
  virtual kernels::KernelFamily family() const = 0;
  virtual std::size_t available() const = 0;  // items the input holds
  virtual std::size_t checked() const = 0;    // items the parity checksum covers
  // Why this backend cannot run the bench (none: it can).
  virtual std::optional<std::string> skip_reason(kernels::Backend& backend) const;
  virtual BenchMeasurement measure(kernels::Backend& backend) = 0;
};

// The SEM family on a DSM: target cells in whole rows spread over the grid, every azimuth.
std::unique_ptr<FamilyBench> make_sem_bench(const Raster<float>& dsm,
                                            const kernels::SemSettings& settings,
                                            const BenchBudget& budget);

}  // namespace umbra::raster

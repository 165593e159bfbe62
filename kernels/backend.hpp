#pragma once
// Backends and how one is chosen. The kernels themselves are families with an interface each
// (kernel_family.hpp); the CPU backend implements every family and is the reference.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include "kernels/kernel_family.hpp"
#include "kernels/sem_kernel.hpp"

namespace umbra::kernels {

// A compute backend: a device (the CPU's cores, one Vulkan device) and the kernel families it
// implements there.
class Backend {
 public:
  virtual ~Backend() = default;
  virtual std::string name() const = 0;         // "cpu", "vulkan"
  virtual std::string device_name() const = 0;  // what it runs on, for logs and benchmarks

  // This backend's implementation of a family (SemKernel, ...), or nullptr when it has none.
  template <class Family>
  Family* find() {
    return static_cast<Family*>(implementation(Family::kFamily));
  }
  bool has(KernelFamily family) { return implementation(family) != nullptr; }
  // The same, or umbra::Error naming the backend and the family.
  template <class Family>
  Family& get() {
    Family* f = find<Family>();
    if (f == nullptr) missing(Family::kFamily);
    return *f;
  }

 protected:
  // The object behind find<F>() for F::kFamily (a pointer to an F), or nullptr.
  virtual void* implementation(KernelFamily family) = 0;
  // For a backend that hands families it lacks to another one (the Vulkan backend's fallback).
  static void* implementation_in(Backend& other, KernelFamily family) {
    return other.implementation(family);
  }
  // implementation() of a backend that holds one object per family it implements:
  // `return implementation_among(family, sem_, voxel_rays_, ...);`
  template <class... Implementations>
  static void* implementation_among(KernelFamily family, Implementations&... implementations) {
    void* found = nullptr;
    ((found = found != nullptr                     ? found
              : family == Implementations::kFamily ? static_cast<void*>(&implementations)
                                                   : nullptr),
     ...);
    return found;
  }

 private:
  [[noreturn]] void missing(KernelFamily family) const;
};

std::unique_ptr<Backend> make_cpu_backend();

// How a backend is chosen (the global flags --backend, --device, --gpu-memory).
struct BackendOptions {
  std::string name = "cpu";      // cpu, vulkan or auto
  int device = -1;               // Vulkan device index (`umbra devices`); -1: the preferred one
  std::uint64_t gpu_memory = 0;  // device memory budget in bytes; 0: 3/4 of the device's
};

// "cpu"; "vulkan" (throws umbra::Error in one line when Vulkan cannot run, or is not built);
// "auto": Vulkan on a GPU when one exists (named in the log), else the CPU, saying why, and the
// CPU again when the GPU later runs out of memory.
std::unique_ptr<Backend> make_backend(const BackendOptions& options);
std::unique_ptr<Backend> make_backend(std::string_view name);

// True when this build has the Vulkan backend (CMake option UMBRA_VULKAN).
bool vulkan_built();

}  // namespace umbra::kernels

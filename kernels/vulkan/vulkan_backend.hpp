#pragma once
// The Vulkan compute backend: the SEM kernel on a GPU (or Mesa's lavapipe CPU device), with the
// same answers as the CPU backend bit for bit (tests/test_sem_parity.cpp).
#include <memory>

#include "kernels/backend.hpp"

namespace umbra::kernels {

// Opens options.device (or the preferred one). Throws gpu::Unavailable when Vulkan cannot run.
// With a fallback, work that does not fit the device (or --method sweep) runs on it instead,
// with one warning; without, that is an error.
std::unique_ptr<Backend> make_vulkan_backend(const BackendOptions& options,
                                             std::unique_ptr<Backend> fallback);

// --backend auto: Vulkan when a GPU (not a CPU device) exists and opens, else the CPU backend;
// says which in one line.
std::unique_ptr<Backend> make_auto_backend(const BackendOptions& options);

}  // namespace umbra::kernels

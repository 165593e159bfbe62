#pragma once
// The one fallback rule of every GPU kernel (DESIGN.md, Backends): work that cannot run on the
// device (out of device memory, a setting the shader does not support) throws gpu::Unavailable.
// With a fallback backend (--backend auto) the rule says so in one line and the fallback takes
// that call and every later one; without (--backend vulkan) the error stands. A family the GPU
// backend does not implement at all goes to the fallback the same way.
#include <memory>
#include <string>
#include <utility>

#include "core/log.hpp"
#include "kernels/backend.hpp"
#include "kernels/vulkan/gpu.hpp"

namespace umbra::kernels::gpu {

class FallbackRule {
 public:
  explicit FallbackRule(std::unique_ptr<Backend> fallback) : fallback_(std::move(fallback)) {}

  bool has_fallback() const { return fallback_ != nullptr; }
  bool fallen_back() const { return fallen_back_; }
  Backend& fallback() const { return *fallback_; }

  // Switches to the fallback for good, saying why; throws `why` when there is none.
  void give_up(const std::string& why) {
    if (!fallback_) throw Unavailable(why);
    if (!fallen_back_) log::warn("{}; falling back to the {} backend", why, fallback_->name());
    fallen_back_ = true;
  }

  // on_gpu(), or on_fallback() when the rule has switched or on_gpu throws Unavailable.
  template <class OnGpu, class OnFallback>
  decltype(auto) run(OnGpu&& on_gpu, OnFallback&& on_fallback) {
    if (fallen_back_) return on_fallback(*fallback_);
    try {
      return on_gpu();
    } catch (const Unavailable& e) {
      give_up(e.what());
      return on_fallback(*fallback_);
    }
  }

 private:
  std::unique_ptr<Backend> fallback_;
  bool fallen_back_ = false;
};

}  // namespace umbra::kernels::gpu

#pragma once
// The backends the parameterised kernel tests run on. A backend that cannot run here (a build
// without Vulkan, a machine with no Vulkan device) makes its tests skipped, never passed.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "kernels/backend.hpp"

namespace umbra::test {

inline std::vector<std::string> kernel_backends() { return {"cpu", "vulkan"}; }

// The backend named, or nullptr with the reason it cannot run here.
std::unique_ptr<kernels::Backend> open_backend(const std::string& name, std::string& why);

}  // namespace umbra::test

// In a test body or SetUp(): opens `name` into `var`, or skips the test saying why.
#define UMBRA_OPEN_BACKEND_OR_SKIP(var, name)         \
  std::string var##_why;                              \
  var = ::umbra::test::open_backend(name, var##_why); \
  if (!var) GTEST_SKIP() << name << ": " << var##_why

#pragma once
// How many TBB workers a host kernel can use now: the arena's concurrency, capped by a
// tbb::global_control (umbra's --threads), which the arena's own count ignores.
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstddef>

namespace umbra::kernels {

inline std::size_t host_worker_count() {
  return std::max<std::size_t>(
      1, std::min<std::size_t>(
             tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism),
             static_cast<std::size_t>(tbb::this_task_arena::max_concurrency())));
}

}  // namespace umbra::kernels

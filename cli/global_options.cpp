#include <tbb/global_control.h>

#include <memory>

#include "cli/commands.hpp"
#include "core/log.hpp"

namespace umbra::cli {

void apply_global_options(const GlobalOptions& global) {
  static std::unique_ptr<tbb::global_control> threads;
  log::set_quiet(global.quiet);
  if (global.threads > 0)
    threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                    static_cast<std::size_t>(global.threads));
}

}  // namespace umbra::cli

#include "core/log.hpp"

#include <atomic>

namespace umbra::log {
namespace {
std::atomic<bool> g_quiet{false};
}
void set_quiet(bool quiet) { g_quiet = quiet; }
bool quiet() { return g_quiet; }
}  // namespace umbra::log

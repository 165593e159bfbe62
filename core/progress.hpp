#pragma once
// A progress bar on stderr for long jobs. Silent when stderr is not a terminal or in quiet mode.
// Thread-safe: workers call advance() from any thread.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace umbra {

class Progress {
 public:
  Progress(std::string label, std::uint64_t total);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::uint64_t amount = 1);
  void finish();

 private:
  void draw(std::uint64_t done);

  std::string label_;
  std::uint64_t total_;
  std::atomic<std::uint64_t> done_{0};
  bool enabled_;
  bool finished_ = false;
  std::mutex draw_mutex_;
  std::chrono::steady_clock::time_point start_;
  // Nanoseconds since start_ of the last draw: read by every advance() without the lock.
  std::atomic<std::int64_t> last_draw_ns_{0};
  std::int64_t elapsed_ns() const;
};

}  // namespace umbra

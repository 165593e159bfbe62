#include "core/progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

#include "core/log.hpp"

namespace umbra {

Progress::Progress(std::string label, std::uint64_t total)
    : label_(std::move(label)),
      total_(total == 0 ? 1 : total),
      enabled_(!log::quiet() && isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()) {}

std::int64_t Progress::elapsed_ns() const {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() -
                                                              start_)
      .count();
}

Progress::~Progress() { finish(); }

void Progress::advance(std::uint64_t amount) {
  const std::uint64_t done = done_.fetch_add(amount) + amount;
  if (!enabled_) return;
  const std::int64_t now = elapsed_ns();
  if (now - last_draw_ns_.load(std::memory_order_relaxed) < 100'000'000 && done < total_) return;
  std::unique_lock lock(draw_mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  last_draw_ns_.store(now, std::memory_order_relaxed);
  draw(done);
}

void Progress::draw(std::uint64_t done) {
  constexpr int kWidth = 30;
  const double fraction = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
  const int filled = static_cast<int>(fraction * kWidth);
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
  fmt::print(stderr, "\r{} [{:<{}}] {:5.1f}%  {:.0f}s left ", label_, std::string(filled, '#'),
             kWidth, 100.0 * fraction, eta);
  std::fflush(stderr);
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (!enabled_) return;
  draw(total_);
  fmt::print(stderr, "\n");
}

}  // namespace umbra

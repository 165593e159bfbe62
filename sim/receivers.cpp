#include "sim/receivers.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include "core/counter_rng.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"

namespace umbra::sim {
namespace {

std::uint32_t epoch_count(const TimeSpan& span) {
  if (!(span.rate_s > 0)) fail("--rate must be > 0 s (got {})", span.rate_s);
  if (!(span.end >= span.start)) fail("the time span ends before it starts");
  const double n = std::floor((span.end - span.start) / span.rate_s + 1e-9) + 1.0;
  if (n > 1e8) fail("{:.0f} epochs per receiver: use a larger --rate or a shorter span", n);
  return static_cast<std::uint32_t>(n);
}

void sort_by_time(ReceiverPlan& plan) {
  std::stable_sort(plan.epochs.begin(), plan.epochs.end(),
                   [](const ReceiverEpoch& a, const ReceiverEpoch& b) {
                     return a.time < b.time || (a.time == b.time && a.receiver < b.receiver);
                   });
}

}  // namespace

Box parse_box(const std::string& text, const char* flag) {
  const std::vector<std::string> f = csv::split_line(text);
  std::optional<double> v[4];
  for (std::size_t i = 0; i < 4 && f.size() == 4; ++i) v[i] = csv::to_number(f[i]);
  if (!v[0] || !v[1] || !v[2] || !v[3] || !(*v[0] < *v[2]) || !(*v[1] < *v[3]))
    fail("{} '{}': expected XMIN,YMIN,XMAX,YMAX with XMIN < XMAX and YMIN < YMAX", flag, text);
  return {*v[0], *v[1], *v[2], *v[3]};
}

ReceiverPlan static_receivers(std::span<const raster::WorldPoint> points, const TimeSpan& span) {
  if (points.empty()) fail("no static receivers");
  const std::uint32_t n = epoch_count(span);
  ReceiverPlan plan;
  plan.rate_s = span.rate_s;
  for (const raster::WorldPoint& p : points) plan.names.push_back(p.id);
  plan.epochs.reserve(static_cast<std::size_t>(n) * points.size());
  for (std::uint32_t k = 0; k < n; ++k)
    for (std::uint32_t r = 0; r < points.size(); ++r)
      plan.epochs.push_back({r, k, span.start + span.rate_s * k, points[r].x, points[r].y});
  return plan;
}

ReceiverPlan walking_receiver(std::span<const raster::WorldPoint> waypoints, const TimeSpan& span,
                              double speed_mps, double pause_s) {
  if (waypoints.empty()) fail("--walk: no waypoints");
  if (!(speed_mps > 0) || speed_mps > 100) fail("--speed must be in (0, 100] m/s");
  if (!(pause_s >= 0)) fail("--pause must be >= 0 s");
  // The loop as legs: pause at waypoint i, then walk to waypoint i + 1 (the first after the last).
  const std::size_t m = waypoints.size();
  std::vector<double> walk_s(m);
  double loop_s = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const raster::WorldPoint& a = waypoints[i];
    const raster::WorldPoint& b = waypoints[(i + 1) % m];
    walk_s[i] = std::hypot(b.x - a.x, b.y - a.y) / speed_mps;
    loop_s += pause_s + walk_s[i];
  }
  const std::uint32_t n = epoch_count(span);
  ReceiverPlan plan;
  plan.rate_s = span.rate_s;
  plan.names.push_back("walk");
  plan.epochs.reserve(n);
  for (std::uint32_t k = 0; k < n; ++k) {
    double t = loop_s > 0 ? std::fmod(span.rate_s * k, loop_s) : 0.0;
    double x = waypoints[0].x, y = waypoints[0].y;
    for (std::size_t i = 0; i < m; ++i) {
      const raster::WorldPoint& a = waypoints[i];
      const raster::WorldPoint& b = waypoints[(i + 1) % m];
      if (t < pause_s) {
        x = a.x, y = a.y;
        break;
      }
      t -= pause_s;
      if (t < walk_s[i]) {
        const double u = t / walk_s[i];
        x = a.x + u * (b.x - a.x), y = a.y + u * (b.y - a.y);
        break;
      }
      t -= walk_s[i];
      x = b.x, y = b.y;
    }
    plan.epochs.push_back({0, k, span.start + span.rate_s * k, x, y});
  }
  return plan;
}

ReceiverPlan random_receivers(std::uint64_t count, const Box& box, const TimeSpan& span,
                              std::uint64_t seed,
                              const std::function<bool(double, double)>& accept) {
  if (count == 0 || count > 1'000'000'000ull) fail("--random must be in 1 .. 1e9 (got {})", count);
  if (!(span.end > span.start)) fail("random receivers need a time span longer than 0 s");
  const CounterRng rng(seed);
  constexpr std::uint64_t kStream = 0x7265636569766572ull;  // "receiver"
  ReceiverPlan plan;
  plan.rate_s = 0;
  plan.epochs.reserve(count);
  for (std::uint64_t i = 0; i < count; ++i) {
    ReceiverEpoch e{static_cast<std::uint32_t>(i), 0, 0, 0, 0};
    int attempt = 0;
    for (;; ++attempt) {
      if (attempt == 1000)
        fail("--box: no valid DSM cell after 1000 random draws (is the box on nodata?)");
      e.x = box.xmin + (box.xmax - box.xmin) * rng.uniform(kStream, i, attempt, 0);
      e.y = box.ymin + (box.ymax - box.ymin) * rng.uniform(kStream, i, attempt, 1);
      if (accept(e.x, e.y)) break;
    }
    e.time = span.start + (span.end - span.start) * rng.uniform(kStream, i, 0, 2);
    plan.epochs.push_back(e);
  }
  sort_by_time(plan);
  return plan;
}

GroundFilter::GroundFilter(const raster::RasterSource& dsm, const raster::RasterSource* terrain)
    : georef_(dsm.georef()), heights_(dsm.read_all()) {
  if (terrain == nullptr) return;
  const raster::Georef& d = terrain->georef();
  const raster::Georef& g = georef_;
  if (d.width != g.width || d.height != g.height ||
      std::abs(d.transform.origin_x - g.transform.origin_x) > 1e-6 ||
      std::abs(d.transform.origin_y - g.transform.origin_y) > 1e-6 ||
      std::abs(d.transform.cell_width_m - g.transform.cell_width_m) > 1e-9)
    fail("--street {}: the terrain model must share the DSM's grid ({} x {} cells)",
         terrain->path().string(), g.width, g.height);
  terrain_ = terrain->read_all();
}

bool GroundFilter::operator()(double x, double y) const {
  const CellIndex c = georef_.transform.cell_at(x, y);
  if (c.row < 0 || c.col < 0 || c.row >= georef_.height || c.col >= georef_.width) return false;
  const float h = heights_.at(c.row, c.col);
  if (std::isnan(h)) return false;
  return terrain_.data.empty() || h - terrain_.at(c.row, c.col) < 0.5f;
}

}  // namespace umbra::sim

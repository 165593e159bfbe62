#include "raster/footprint_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace umbra::raster {

PlanBox extent_of(std::span<const PlanPolygon> polygons) {
  PlanBox box;
  for (const PlanPolygon& p : polygons) {
    box.xmin = std::min(box.xmin, p.xmin), box.ymin = std::min(box.ymin, p.ymin);
    box.xmax = std::max(box.xmax, p.xmax), box.ymax = std::max(box.ymax, p.ymax);
  }
  return box;
}

PlanPolygon make_plan_polygon(const std::vector<Ring>& rings) {
  PlanPolygon p;
  p.xmin = p.ymin = std::numeric_limits<double>::infinity();
  p.xmax = p.ymax = -std::numeric_limits<double>::infinity();
  for (Ring r : rings) {
    if (r.size() < 3) continue;
    if (r.front() != r.back()) r.push_back(r.front());
    for (const auto& v : r) {
      p.xmin = std::min(p.xmin, v[0]), p.xmax = std::max(p.xmax, v[0]);
      p.ymin = std::min(p.ymin, v[1]), p.ymax = std::max(p.ymax, v[1]);
    }
    p.rings.push_back(std::move(r));
  }
  return p;
}

double signed_area(const Ring& r) {
  double a = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const auto& p = r[i];
    const auto& q = r[(i + 1) % r.size()];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

std::vector<std::vector<Ring>> polygons_of(std::vector<Ring> rings) {
  for (auto& r : rings)
    if (r.size() > 1 && r.front() == r.back()) r.pop_back();
  std::vector<int> parent(rings.size(), -1);
  std::vector<bool> hole(rings.size(), false);
  for (std::size_t i = 0; i < rings.size(); ++i) {
    int depth = 0;
    double smallest = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < rings.size(); ++j) {
      if (i == j || rings[j].size() < 3 || rings[i].empty()) continue;
      const PlanPolygon pj = make_plan_polygon({rings[j]});
      if (!contains(pj, rings[i][0][0], rings[i][0][1])) continue;
      ++depth;
      const double a = std::abs(signed_area(rings[j]));
      if (a < smallest) smallest = a, parent[i] = static_cast<int>(j);
    }
    hole[i] = depth % 2 == 1;
  }
  std::vector<std::vector<Ring>> out;
  std::vector<int> slot(rings.size(), -1);
  for (std::size_t i = 0; i < rings.size(); ++i)
    if (!hole[i] && rings[i].size() >= 3) {
      if (signed_area(rings[i]) < 0) std::reverse(rings[i].begin(), rings[i].end());
      slot[i] = static_cast<int>(out.size());
      out.push_back({rings[i]});
    }
  for (std::size_t i = 0; i < rings.size(); ++i)
    if (hole[i] && parent[i] >= 0 && slot[static_cast<std::size_t>(parent[i])] >= 0) {
      if (signed_area(rings[i]) > 0) std::reverse(rings[i].begin(), rings[i].end());
      out[static_cast<std::size_t>(slot[static_cast<std::size_t>(parent[i])])].push_back(rings[i]);
    }
  return out;
}

bool contains(const PlanPolygon& polygon, double x, double y) {
  if (x < polygon.xmin || x > polygon.xmax || y < polygon.ymin || y > polygon.ymax) return false;
  bool inside = false;  // even-odd rule over every ring: holes count out
  for (const Ring& r : polygon.rings)
    for (std::size_t i = 0; i + 1 < r.size(); ++i) {
      const auto& a = r[i];
      const auto& b = r[i + 1];
      if ((a[1] > y) != (b[1] > y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]))
        inside = !inside;
    }
  return inside;
}

RayHit first_entry(const PlanPolygon& polygon, double x, double y, double sin_az, double cos_az) {
  // Quick rejection: the ray against the bounding box (slab test).
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  const auto slab = [&](double origin, double direction, double lo, double hi) {
    if (direction == 0) return origin >= lo && origin <= hi;
    double a = (lo - origin) / direction, b = (hi - origin) / direction;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a), t1 = std::min(t1, b);
    return t0 <= t1;
  };
  if (!slab(x, sin_az, polygon.xmin, polygon.xmax) || !slab(y, cos_az, polygon.ymin, polygon.ymax))
    return {};
  if (contains(polygon, x, y)) return {RayHitKind::inside, 0, 0, 0, 0};
  RayHit hit;
  double nearest = std::numeric_limits<double>::infinity();
  double along = 0;  // perimeter up to vertex i, over the rings in order
  for (std::size_t k = 0; k < polygon.rings.size(); ++k) {
    const Ring& r = polygon.rings[k];
    for (std::size_t i = 0; i + 1 < r.size(); ++i) {
      // Solve (x, y) + t (sin, cos) = a + s (b - a) for t >= 0, s in [0, 1].
      const double ex = r[i + 1][0] - r[i][0], ey = r[i + 1][1] - r[i][1];
      const double length = std::hypot(ex, ey);
      const double denom = sin_az * ey - cos_az * ex;
      if (denom != 0) {  // else parallel to the edge
        const double dx = r[i][0] - x, dy = r[i][1] - y;
        const double t = (dx * ey - dy * ex) / denom;
        const double s = (dx * cos_az - dy * sin_az) / denom;
        if (t >= 0 && s >= 0 && s <= 1 && t < nearest) {
          nearest = t;
          hit = {RayHitKind::enters, t, k, i, along + s * length};
        }
      }
      along += length;
    }
  }
  return std::isfinite(nearest) ? hit : RayHit{};
}

double distance_to(const PlanPolygon& polygon, double x, double y) {
  if (contains(polygon, x, y)) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (const Ring& r : polygon.rings)
    for (std::size_t i = 0; i + 1 < r.size(); ++i) {
      const double ex = r[i + 1][0] - r[i][0], ey = r[i + 1][1] - r[i][1];
      const double len2 = ex * ex + ey * ey;
      double u = len2 > 0 ? ((x - r[i][0]) * ex + (y - r[i][1]) * ey) / len2 : 0;
      u = std::clamp(u, 0.0, 1.0);
      best = std::min(best, std::hypot(x - (r[i][0] + u * ex), y - (r[i][1] + u * ey)));
    }
  return best;
}

}  // namespace umbra::raster

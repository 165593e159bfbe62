#include "mapping/roadside_solver.hpp"

#include <algorithm>

namespace umbra::mapping {

std::uint32_t violations_at(std::span<const Constraint> constraints, double height_m) {
  std::uint32_t v = 0;
  for (const Constraint& c : constraints) v += c.blocked ? (c.z_m > height_m) : (c.z_m <= height_m);
  return v;
}

CellHeight solve_cell(std::span<const Constraint> constraints, double min_height_m) {
  CellHeight out;
  out.constraints = static_cast<std::uint32_t>(constraints.size());
  if (constraints.empty()) return out;
  std::vector<double> los, blocked;
  for (const Constraint& c : constraints) (c.blocked ? blocked : los).push_back(c.z_m);
  std::sort(los.begin(), los.end());
  std::sort(blocked.begin(), blocked.end());
  const auto violations = [&](double h) {
    const auto los_violated = std::upper_bound(los.begin(), los.end(), h) - los.begin();
    const auto blocked_violated =
        blocked.end() - std::upper_bound(blocked.begin(), blocked.end(), h);
    return static_cast<std::uint32_t>(los_violated + blocked_violated);
  };
  double best_h = 0;
  std::uint32_t best = violations(0.0);
  for (const double z : blocked)
    if (const std::uint32_t v = violations(z); v < best) best = v, best_h = z;
  if (best_h < min_height_m) best_h = 0, best = violations(0.0);
  out.height_m = best_h;
  out.violations = best;
  return out;
}

std::vector<SideProfile> solve_profiles(const ConstraintSet& set, const RoadsideParameters& p) {
  std::vector<SideProfile> profiles;
  for (const SideGrid& g : set.grids) {
    SideProfile prof;
    prof.segment = g.segment, prof.side = g.side, prof.length_m = g.length_m;
    prof.cell_m = p.cell_m;
    for (const auto& cell : g.cells) prof.cells.push_back(solve_cell(cell, p.min_height_m));
    profiles.push_back(std::move(prof));
  }
  return profiles;
}

std::vector<Cuboid> merge_cuboids(std::span<const SideProfile> profiles,
                                  const RoadsideParameters& p) {
  std::vector<Cuboid> cuboids;
  for (const SideProfile& prof : profiles) {
    std::vector<double> heights;  // of the open cuboid
    double height_sum = 0;
    Cuboid open;
    const auto close = [&] {
      if (heights.empty()) return;
      std::vector<double> sorted = heights;
      std::sort(sorted.begin(), sorted.end());
      const std::size_t n = sorted.size();
      open.height_m = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
      open.cells = static_cast<std::uint32_t>(n);
      cuboids.push_back(open);
      heights.clear();
      height_sum = 0;
    };
    for (std::size_t k = 0; k < prof.cells.size(); ++k) {
      const CellHeight& c = prof.cells[k];
      const bool building = std::isfinite(c.height_m) && c.height_m >= p.min_height_m;
      if (!building) {
        close();
        continue;
      }
      if (!heights.empty() &&
          std::abs(c.height_m - height_sum / static_cast<double>(heights.size())) >
              p.merge_tolerance_m)
        close();
      if (heights.empty()) {
        open = Cuboid{};
        open.segment = prof.segment, open.side = prof.side;
        open.s_start_m = prof.cell_start(k);
      }
      heights.push_back(c.height_m);
      height_sum += c.height_m;
      open.s_end_m = prof.cell_end(k);
      open.violations += c.violations;
      open.constraints += c.constraints;
    }
    close();
  }
  return cuboids;
}

RoadsideModel solve_roadside(const ConstraintSet& set, const RoadsideParameters& p,
                             const std::string& crs_wkt, double ground_m) {
  RoadsideModel model;
  model.profiles = solve_profiles(set, p);
  model.cuboids = merge_cuboids(model.profiles, p);
  model.crs_wkt = crs_wkt;
  model.ground_m = ground_m;
  if (!std::isfinite(model.ground_m)) {
    std::vector<double> g = set.receiver_ground_m;
    model.ground_m = 0;
    if (!g.empty()) {
      std::nth_element(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(g.size() / 2), g.end());
      model.ground_m = g[g.size() / 2];
    }
  }
  return model;
}

}  // namespace umbra::mapping

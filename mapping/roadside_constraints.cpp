#include "mapping/roadside_constraints.hpp"

#include <algorithm>
#include <cmath>

#include "core/angles.hpp"
#include "core/error.hpp"

namespace umbra::mapping {
namespace {

constexpr double kEdgeAllowanceDeg = 1e-9;

// The signal's azimuth relative to the road direction, in (-180, 180]: negative to the left.
double relative_azimuth_deg(double grid_az_deg, double road_azimuth_deg) {
  double d = std::fmod(grid_az_deg - road_azimuth_deg, 360.0);
  if (d <= -180.0) d += 360.0;
  if (d > 180.0) d -= 360.0;
  return d;
}

}  // namespace

std::optional<RoadSide> select_signal(double grid_az_deg, double el_deg, double road_azimuth_deg,
                                      const RoadsideParameters& p) {
  if (el_deg < p.min_elevation_deg - kEdgeAllowanceDeg) return std::nullopt;
  const double d = relative_azimuth_deg(grid_az_deg, road_azimuth_deg);
  if (std::abs(std::abs(d) - 90.0) > p.cross_street_deg + kEdgeAllowanceDeg) return std::nullopt;
  return d < 0 ? RoadSide::left : RoadSide::right;
}

FacadeHit facade_hit(double s_m, double offset_m, double grid_az_deg, double el_deg,
                     double road_azimuth_deg, RoadSide side, const RoadsideParameters& p) {
  const double half = 0.5 * p.road_width_m;
  const double offset = std::clamp(offset_m, -half, half);
  const double perpendicular = side == RoadSide::left ? half - offset : half + offset;
  const double d_rad = deg_to_rad(relative_azimuth_deg(grid_az_deg, road_azimuth_deg));
  const double distance = perpendicular / std::abs(std::sin(d_rad));
  return {s_m + distance * std::cos(d_rad),
          p.antenna_height_m + distance * std::tan(deg_to_rad(std::min(
                                              89.0, el_deg + p.diffraction_allowance_deg)))};
}

ConstraintSet build_constraints(const gnss::MapObservations& obs,
                                std::span<const std::optional<SignalClass>> classes,
                                const Road& road, const RoadsideParameters& p) {
  if (classes.size() != obs.size()) fail("build_constraints: one class per observation expected");
  ConstraintSet set;
  const auto& segments = road.segments();
  for (std::size_t s = 0; s < segments.size(); ++s)
    for (RoadSide side : {RoadSide::left, RoadSide::right}) {
      SideGrid g;
      g.segment = s, g.side = side, g.length_m = segments[s].length_m;
      // A last cell shorter than a thousandth of a cell (a rounding of the length) is left out.
      g.cells.resize(static_cast<std::size_t>(std::ceil(g.length_m / p.cell_m - 1e-3)));
      if (g.cells.empty()) g.cells.resize(1);
      set.grids.push_back(std::move(g));
    }
  std::vector<std::optional<RoadPlacement>> placed(obs.positions());
  for (std::size_t r = 0; r < obs.positions(); ++r) {
    auto at = road.place(obs.x[r], obs.y[r]);
    if (at && std::abs(at->offset_m) > 0.5 * p.road_width_m + p.off_road_m) at.reset();
    if (at && p.lateral == LateralPosition::centre) at->offset_m = 0;
    placed[r] = at;
    if (at) {
      ++set.stats.receivers_on_road;
      set.receiver_ground_m.push_back(obs.z[r] - p.antenna_height_m);
    } else {
      ++set.stats.receivers_off_road;
    }
  }
  ConstraintStats& st = set.stats;
  st.signals = obs.size();
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (!classes[i]) {
      ++st.unclassified;
      continue;
    }
    const auto& at = placed[obs.receiver[i]];
    if (!at) {
      ++st.off_road;
      continue;
    }
    const RoadSegment& seg = segments[at->segment];
    if (obs.el_deg[i] < p.min_elevation_deg - kEdgeAllowanceDeg) {
      ++st.low_elevation;
      continue;
    }
    const auto side = select_signal(obs.grid_az_deg[i], obs.el_deg[i], seg.azimuth_deg, p);
    if (!side) {
      ++st.along_road;
      continue;
    }
    const FacadeHit hit = facade_hit(at->s_m, at->offset_m, obs.grid_az_deg[i], obs.el_deg[i],
                                     seg.azimuth_deg, *side, p);
    if (hit.s_m < 0 || hit.s_m >= seg.length_m) {
      ++st.beyond_segment;
      continue;
    }
    SideGrid& g = set.grids[2 * at->segment + (*side == RoadSide::left ? 0 : 1)];
    const auto k = std::min(g.cells.size() - 1, static_cast<std::size_t>(hit.s_m / p.cell_m));
    g.cells[k].push_back({hit.z_m, *classes[i] != SignalClass::los});
    ++st.used;
  }
  return set;
}

}  // namespace umbra::mapping

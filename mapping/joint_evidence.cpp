#include "mapping/joint_evidence.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

#include "core/counter_rng.hpp"
#include "core/error.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/grid_walk.hpp"

namespace umbra::mapping {
namespace {

// Epoch of each observation: its (time, receiver) pair, numbered in first-seen order.
std::vector<std::uint32_t> number_epochs(const gnss::MapObservations& obs, std::size_t& epochs,
                                         std::vector<std::uint32_t>& receiver_of_epoch) {
  std::vector<std::uint32_t> order(obs.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (obs.time[a] != obs.time[b]) return obs.time[a] < obs.time[b];
    return obs.receiver[a] < obs.receiver[b];
  });
  std::vector<std::uint32_t> epoch(obs.size());
  epochs = 0;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t i = order[k], prev = k ? order[k - 1] : 0;
    if (k == 0 || obs.time[i] != obs.time[prev] || obs.receiver[i] != obs.receiver[prev]) {
      ++epochs;
      receiver_of_epoch.push_back(obs.receiver[i]);
    }
    epoch[i] = static_cast<std::uint32_t>(epochs - 1);
  }
  return epoch;
}

// The share of signals blocked by something that is not a footprint (trees, buildings beyond
// the footprints' extent, the difference between a roof and its model), from the signals whose
// path enters no footprint from any candidate position: the weight eps that maximises
// sum log((1 - eps) r + eps) over their likelihood ratios r = P(z | free) / P(z | blocked), per
// band of kClutterBand degrees of elevation and clutter class (a band with fewer than
// kClutterMinimum signals takes the share over all of its class). Classes by the rise of the
// path where it leaves the footprints' extent, with or without the elevation, scored worse on
// the Delft simulation than the voxel map's clutter.
constexpr double kClutterBand = 5.0;
constexpr std::size_t kClutterMinimum = 100;

std::size_t clutter_band(double el_deg) {
  return std::min(kClutterBands - 1,
                  static_cast<std::size_t>(std::max(0.0, el_deg) / kClutterBand));
}

double clutter_share(const std::vector<double>& ratios) {
  const auto slope = [&](double eps) {
    double d = 0;
    for (const double r : ratios) d += (1.0 - r) / ((1.0 - eps) * r + eps);
    return d;
  };
  if (ratios.empty() || slope(0.0) <= 0) return 0.0;
  double lo = 0.0, hi = 0.99;
  if (slope(hi) >= 0) return hi;
  for (int it = 0; it < 50; ++it) {
    const double mid = 0.5 * (lo + hi);
    (slope(mid) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

std::size_t clutter_index(std::span<const std::uint8_t> under_clutter, std::size_t i,
                          double el_deg) {
  return (under_clutter.empty() ? 0 : under_clutter[i]) * kClutterBands + clutter_band(el_deg);
}

std::vector<double> clutter_shares(const gnss::MapObservations& obs,
                                   const std::vector<std::uint8_t>& enters,
                                   const std::vector<double>& log_ratio,
                                   const SignalSettings& signals,
                                   std::span<const std::uint8_t> under_clutter) {
  const std::size_t classes = under_clutter.empty() ? 1 : 2;
  std::vector<std::vector<double>> ratios(classes * kClutterBands), all(classes);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (enters[i] || !std::isfinite(log_ratio[i]) || !(obs.el_deg[i] > signals.min_elevation_deg))
      continue;
    const std::size_t k = clutter_index(under_clutter, i, obs.el_deg[i]);
    ratios[k].push_back(std::exp(log_ratio[i]));
    all[k / kClutterBands].push_back(std::exp(log_ratio[i]));
  }
  std::vector<double> out(classes * kClutterBands);
  for (std::size_t c = 0; c < classes; ++c) {
    const double pooled = clutter_share(all[c]);
    for (std::size_t b = 0; b < kClutterBands; ++b) {
      const std::vector<double>& r = ratios[c * kClutterBands + b];
      out[c * kClutterBands + b] = r.size() >= kClutterMinimum ? clutter_share(r) : pooled;
    }
  }
  return out;
}

}  // namespace

JointEvidence gather_joint_evidence(const gnss::MapObservations& obs,
                                    const raster::BuildingSet& buildings,
                                    const SignalSettings& signals, const JointSettings& st,
                                    kernels::Backend& backend,
                                    std::span<const std::uint8_t> under_clutter) {
  if (!under_clutter.empty() && under_clutter.size() != obs.size())
    fail("joint: {} clutter classes for {} observations", under_clutter.size(), obs.size());
  JointEvidence ev;
  std::vector<std::uint32_t> receiver_of_epoch;
  const std::vector<std::uint32_t> epoch = number_epochs(obs, ev.epochs, receiver_of_epoch);
  // Each epoch's sigma: its first row's own where the rows carry one, else the settings' one.
  std::vector<double> epoch_sigma(ev.epochs, st.position_sigma_m);
  if (!st.row_sigma_h_m.empty()) {
    if (st.row_sigma_h_m.size() != obs.size())
      fail("joint: {} receiver sigmas for {} observations", st.row_sigma_h_m.size(), obs.size());
    for (std::size_t i = obs.size(); i-- > 0;) epoch_sigma[epoch[i]] = st.row_sigma_h_m[i];
  }
  const bool sampled =
      std::any_of(epoch_sigma.begin(), epoch_sigma.end(), [](double s) { return s > 0; });
  ev.candidates = sampled ? st.position_samples : 1;
  const auto P = static_cast<std::size_t>(ev.candidates);
  // The table with one receiver position per epoch, moved to each candidate in turn.
  gnss::MapObservations moved = obs;
  moved.receiver = epoch;
  moved.x.resize(ev.epochs), moved.y.resize(ev.epochs), moved.z.resize(ev.epochs);
  moved.convergence_deg.resize(ev.epochs);
  for (std::size_t e = 0; e < ev.epochs; ++e) {
    moved.z[e] = obs.z[receiver_of_epoch[e]];
    moved.convergence_deg[e] = obs.convergence_deg[receiver_of_epoch[e]];
  }
  SignalSettings crossing = signals;
  if (std::isnan(crossing.impute_dbhz)) crossing.impute_dbhz = 10;  // kept; the value is unused
  const CounterRng rng(st.seed);
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  ev.inside.assign(ev.epochs * P, 0);
  std::vector<double> candidate_x(ev.epochs * P), candidate_y(ev.epochs * P);
  struct Row {
    std::uint32_t epoch, candidate, path;
  };
  std::vector<Row> rows;
  std::vector<FootprintSignals> passes;
  for (std::size_t c = 0; c < P; ++c) {
    const double u = (static_cast<double>(c) + 0.5) / static_cast<double>(P);
    // The ring's radius in sigmas: the candidates sample the horizontal error's distribution.
    const double ring = P == 1 ? 0.0 : std::sqrt(-2.0 * std::log1p(-u));
    for (std::size_t e = 0; e < ev.epochs; ++e) {
      const double radius = ring * epoch_sigma[e];
      const double turn = 2.0 * std::numbers::pi * rng.uniform(41, e);
      const double angle = turn + golden * static_cast<double>(c);
      moved.x[e] = candidate_x[e * P + c] = obs.x[receiver_of_epoch[e]] + radius * std::sin(angle);
      moved.y[e] = candidate_y[e * P + c] = obs.y[receiver_of_epoch[e]] + radius * std::cos(angle);
    }
    passes.push_back(cross_footprints(moved, buildings, crossing, backend));
    const FootprintSignals& sig = passes.back();
    for (const std::uint32_t i : sig.inside_rows) ev.inside[epoch[i] * P + c] = 1;
    for (std::size_t p = 0; p < sig.paths(); ++p)
      rows.push_back({epoch[sig.observation[p]], static_cast<std::uint32_t>(c),
                      static_cast<std::uint32_t>(p)});
  }
  // Each signal's log P(z | free) - log P(z | blocked), and which ones enter a footprint.
  std::vector<double> log_ratio(obs.size(), NAN);
  for (std::size_t i = 0; i < obs.size(); ++i)
    log_ratio[i] = obs.received[i] ? (std::isfinite(obs.cn0_dbhz[i])
                                          ? st.sensor.log_ratio(obs.cn0_dbhz[i], obs.el_deg[i])
                                          : NAN)
                                   : st.sensor.missing_log_ratio();
  std::vector<std::uint8_t> enters(obs.size(), 0);
  for (const FootprintSignals& sig : passes) {
    for (const std::uint32_t i : sig.observation) enters[i] = 1;
    for (const std::uint32_t i : sig.inside_rows) enters[i] = 1;
  }
  ev.clutter = clutter_shares(obs, enters, log_ratio, signals, under_clutter);
  std::stable_sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) {
    return a.epoch != b.epoch ? a.epoch < b.epoch : a.candidate < b.candidate;
  });
  ev.epoch_first.assign(ev.epochs + 1, 0);
  for (const Row& r : rows) ++ev.epoch_first[r.epoch + 1];
  std::partial_sum(ev.epoch_first.begin(), ev.epoch_first.end(), ev.epoch_first.begin());
  ev.crossing_first.push_back(0);
  for (const Row& r : rows) {
    const FootprintSignals& sig = passes[r.candidate];
    const std::uint32_t i = sig.observation[r.path];
    // Blocked by a roof: P(z | blocked); free of every roof: still blocked by clutter with its
    // class's share.
    const double eps = ev.clutter[clutter_index(under_clutter, i, obs.el_deg[i])];
    const double r_free = std::exp(log_ratio[i]);
    ev.candidate.push_back(static_cast<std::uint16_t>(r.candidate));
    ev.tan_el.push_back(static_cast<float>(obs.tan_el[i]));
    const double az = obs.grid_az_deg[i] * std::numbers::pi / 180.0;
    ev.x.push_back(candidate_x[r.epoch * P + r.candidate]);
    ev.y.push_back(candidate_y[r.epoch * P + r.candidate]);
    ev.dir_x.push_back(static_cast<float>(std::sin(az)));
    ev.dir_y.push_back(static_cast<float>(std::cos(az)));
    ev.z0.push_back(static_cast<float>(obs.receiver_z(i) - signals.height_offset_m));
    ev.blocked_log_ratio.push_back(static_cast<float>(-std::log((1.0 - eps) * r_free + eps)));
    for (std::uint32_t k = sig.first[r.path]; k < sig.first[r.path + 1]; ++k) {
      ev.footprint.push_back(sig.crossings[k].footprint);
      ev.height_m.push_back(sig.crossings[k].height_m);
    }
    ev.crossing_first.push_back(static_cast<std::uint32_t>(ev.footprint.size()));
  }
  return ev;
}

JointCells split_joint_cells(JointEvidence ev, const std::vector<raster::PlanPolygon>& polygons,
                             const std::vector<double>& ceiling, double cell) {
  const raster::PlanBox extent = raster::extent_of(polygons);
  const double x0 = extent.xmin, y0 = extent.ymin, x1 = extent.xmax, y1 = extent.ymax;
  raster::Georef grid;
  grid.transform = {x0, cell, y1, cell};
  grid.width = static_cast<std::int64_t>(std::ceil((x1 - x0) / cell)) + 1;
  grid.height = static_cast<std::int64_t>(std::ceil((y1 - y0) / cell)) + 1;
  if (static_cast<double>(grid.width) * static_cast<double>(grid.height) > 4e8)
    fail("joint: {} m cells over the footprints' {:.0f} x {:.0f} m box are too many", cell, x1 - x0,
         y1 - y0);
  std::vector<std::int32_t> unit_of(static_cast<std::size_t>(grid.width * grid.height), -1);
  JointCells out;
  std::vector<std::int32_t> whole(polygons.size(), -1);
  for (std::size_t f = 0; f < polygons.size(); ++f) {
    std::size_t count = 0;
    raster::for_each_cell_inside(grid, polygons[f], [&](std::size_t index) {
      if (unit_of[index] >= 0) return;
      unit_of[index] = static_cast<std::int32_t>(out.footprint.size());
      out.footprint.push_back(static_cast<std::uint32_t>(f));
      ++count;
    });
    if (count == 0) {
      whole[f] = static_cast<std::int32_t>(out.footprint.size());
      out.footprint.push_back(static_cast<std::uint32_t>(f));
    }
  }
  JointEvidence& e = out.evidence;
  // The paths as they are; the crossings anew.
  e.epochs = ev.epochs;
  e.candidates = ev.candidates;
  e.epoch_first = std::move(ev.epoch_first);
  e.candidate = std::move(ev.candidate);
  e.blocked_log_ratio = std::move(ev.blocked_log_ratio);
  e.tan_el = std::move(ev.tan_el);
  e.inside = std::move(ev.inside);
  e.clutter = std::move(ev.clutter);
  e.crossing_first.assign(1, 0);
  const auto push = [&](std::uint32_t unit, double z) {
    e.footprint.push_back(unit);
    e.height_m.push_back(static_cast<float>(z));
  };
  for (std::size_t p = 0; p + 1 < ev.crossing_first.size(); ++p) {
    const double dx = ev.dir_x[p], dy = ev.dir_y[p], t_el = e.tan_el[p], z0 = ev.z0[p];
    for (std::uint32_t k = ev.crossing_first[p]; k < ev.crossing_first[p + 1]; ++k) {
      const std::uint32_t f = ev.footprint[k];
      if (whole[f] >= 0) {
        push(static_cast<std::uint32_t>(whole[f]), ev.height_m[k]);
        continue;
      }
      const raster::PlanPolygon& poly = polygons[f];
      // From the entry to where the path leaves the footprint's box.
      double t = (ev.height_m[k] - z0) / t_el, t_out = INFINITY;
      if (std::abs(dx) > 1e-12)
        t_out = std::min(t_out, ((dx > 0 ? poly.xmax : poly.xmin) - ev.x[p]) / dx);
      if (std::abs(dy) > 1e-12)
        t_out = std::min(t_out, ((dy > 0 ? poly.ymax : poly.ymin) - ev.y[p]) / dy);
      t_out = std::min(t_out, (ceiling[f] - z0) / t_el);  // beyond: too high for its cells
      raster::walk_grid_cells(
          grid.transform, ev.x[p], ev.y[p], dx, dy, t,
          [&](std::int64_t row, std::int64_t col, double t_cell) {
            if (t_cell > t_out || col < 0 || row < 0 || col >= grid.width || row >= grid.height)
              return false;
            const std::int32_t u = unit_of[static_cast<std::size_t>(row * grid.width + col)];
            if (u >= 0 && out.footprint[static_cast<std::size_t>(u)] == f)
              push(static_cast<std::uint32_t>(u), z0 + t_cell * t_el);
            return true;
          });
    }
    e.crossing_first.push_back(static_cast<std::uint32_t>(e.footprint.size()));
  }
  return out;
}

}  // namespace umbra::mapping

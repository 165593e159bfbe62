#include "mapping/joint_roofs.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <numbers>
#include <numeric>

#include "core/counter_rng.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"

namespace umbra::mapping {

void JointSettings::validate() const {
  if (!(position_sigma_m >= 0 && position_sigma_m <= 100))
    fail("--position-sigma {} must be in [0, 100] m", position_sigma_m);
  if (position_samples < 1 || position_samples > 256)
    fail("--position-samples {} must be in 1..256", position_samples);
  if (!(step_m >= 0.01 && step_m <= 5)) fail("--step {} must be in [0.01, 5] m", step_m);
  if (max_sweeps < 1) fail("joint: at least one sweep");
  if (roof_depths_m.empty() || !std::is_sorted(roof_depths_m.begin(), roof_depths_m.end()) ||
      !(roof_depths_m.front() >= 0 && roof_depths_m.back() <= 50))
    fail("--roof-depths must ascend within [0, 50] m");
  sensor.validate("the sensor model");
}

namespace {

constexpr double kInterval = 1.92;      // half the chi-squared(1) 95 % quantile
constexpr double kCellHeadroom = 20.0;  // m above a footprint's roof: its cells stop there

// Every candidate path of every epoch, grouped by epoch (then candidate), with its crossings.
struct Evidence {
  std::size_t epochs = 0;
  int candidates = 1;
  std::vector<std::uint32_t> epoch_first;     // epochs + 1 offsets into the paths
  std::vector<std::uint16_t> candidate;       // per path
  std::vector<float> blocked_log_ratio;       // per path: log P(z | blocked) - log P(z | free)
  std::vector<float> tan_el;                  // per path
  std::vector<double> x, y;                   // per path: the candidate position
  std::vector<float> dir_x, dir_y, z0;        // per path: its direction, and height at the start
  std::vector<std::uint32_t> crossing_first;  // paths + 1 offsets into the crossings
  std::vector<std::uint32_t> footprint;       // per crossing: the footprint, or cell, entered
  std::vector<float> height_m;                // per crossing: where the path enters it
  std::vector<std::uint8_t> inside;           // per (epoch, candidate): weight 0
  std::vector<double> clutter;                // per elevation band: blocked by no footprint
};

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
// band of kClutterBand degrees of elevation (a band with fewer than kClutterMinimum signals
// takes the share over all of them). Classes by the rise of the path where it leaves the
// footprints' extent, with or without the elevation, scored worse on the Delft simulation.
constexpr double kClutterBand = 5.0;
constexpr std::size_t kClutterBands = 18;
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

std::vector<double> clutter_by_elevation(const gnss::MapObservations& obs,
                                         const std::vector<std::uint8_t>& enters,
                                         const std::vector<double>& log_ratio,
                                         const SignalSettings& signals) {
  std::vector<std::vector<double>> ratios(kClutterBands);
  std::vector<double> all;
  for (std::size_t i = 0; i < obs.size(); ++i) {
    if (enters[i] || !std::isfinite(log_ratio[i]) || !(obs.el_deg[i] > signals.min_elevation_deg))
      continue;
    ratios[clutter_band(obs.el_deg[i])].push_back(std::exp(log_ratio[i]));
    all.push_back(std::exp(log_ratio[i]));
  }
  const double pooled = clutter_share(all);
  std::vector<double> out(kClutterBands, pooled);
  for (std::size_t b = 0; b < kClutterBands; ++b)
    if (ratios[b].size() >= kClutterMinimum) out[b] = clutter_share(ratios[b]);
  return out;
}

Evidence gather_evidence(const gnss::MapObservations& obs, const raster::BuildingSet& buildings,
                         const SignalSettings& signals, const JointSettings& st,
                         kernels::Backend& backend) {
  Evidence ev;
  std::vector<std::uint32_t> receiver_of_epoch;
  const std::vector<std::uint32_t> epoch = number_epochs(obs, ev.epochs, receiver_of_epoch);
  ev.candidates = st.position_sigma_m > 0 ? st.position_samples : 1;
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
    const double radius = P == 1 ? 0.0 : st.position_sigma_m * std::sqrt(-2.0 * std::log1p(-u));
    for (std::size_t e = 0; e < ev.epochs; ++e) {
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
  ev.clutter = clutter_by_elevation(obs, enters, log_ratio, signals);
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
    const double eps = ev.clutter[clutter_band(obs.el_deg[i])];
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

// Every footprint cut into cells of `cell` metres (the cells of a grid over the footprints' box
// whose centres are inside it; a footprint with none is one cell of its own), and the evidence
// read per cell: a path that enters a footprint enters each of its cells that it crosses from
// there on, at the height where it crosses into that cell.
struct Cells {
  std::vector<std::uint32_t> footprint;  // per cell
  Evidence evidence;
};

Cells split_into_cells(Evidence ev, const std::vector<raster::PlanPolygon>& polygons,
                       const std::vector<double>& ceiling, double cell) {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (const raster::PlanPolygon& p : polygons) {
    x0 = std::min(x0, p.xmin), y0 = std::min(y0, p.ymin);
    x1 = std::max(x1, p.xmax), y1 = std::max(y1, p.ymax);
  }
  raster::Georef grid;
  grid.transform = {x0, cell, y1, cell};
  grid.width = static_cast<std::int64_t>(std::ceil((x1 - x0) / cell)) + 1;
  grid.height = static_cast<std::int64_t>(std::ceil((y1 - y0) / cell)) + 1;
  if (static_cast<double>(grid.width) * static_cast<double>(grid.height) > 4e8)
    fail("joint: {} m cells over the footprints' {:.0f} x {:.0f} m box are too many", cell, x1 - x0,
         y1 - y0);
  std::vector<std::int32_t> unit_of(static_cast<std::size_t>(grid.width * grid.height), -1);
  Cells out;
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
  Evidence& e = out.evidence;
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
      const double px = ev.x[p] + (t + 1e-6) * dx, py = ev.y[p] + (t + 1e-6) * dy;
      auto col = static_cast<std::int64_t>(std::floor((px - x0) / cell));
      auto row = static_cast<std::int64_t>(std::floor((y1 - py) / cell));
      const double step_x = std::abs(dx) > 1e-12 ? cell / std::abs(dx) : INFINITY;
      const double step_y = std::abs(dy) > 1e-12 ? cell / std::abs(dy) : INFINITY;
      double next_x = std::abs(dx) > 1e-12
                          ? (x0 + static_cast<double>(col + (dx > 0)) * cell - ev.x[p]) / dx
                          : INFINITY;
      double next_y = std::abs(dy) > 1e-12
                          ? (y1 - static_cast<double>(row + (dy < 0)) * cell - ev.y[p]) / dy
                          : INFINITY;
      t_out = std::min(t_out, (ceiling[f] - z0) / t_el);  // beyond: too high for its cells
      while (t <= t_out && col >= 0 && row >= 0 && col < grid.width && row < grid.height) {
        const std::int32_t u = unit_of[static_cast<std::size_t>(row * grid.width + col)];
        if (u >= 0 && out.footprint[static_cast<std::size_t>(u)] == f)
          push(static_cast<std::uint32_t>(u), z0 + t * t_el);
        if (next_x < next_y) {
          t = next_x, next_x += step_x, col += dx > 0 ? 1 : -1;
        } else {
          t = next_y, next_y += step_y, row += dy > 0 ? -1 : 1;
        }
      }
    }
    e.crossing_first.push_back(static_cast<std::uint32_t>(e.footprint.size()));
  }
  return out;
}

// One footprint's roof grid: candidate roof k is low + k step; a path entering at z is blocked
// by roofs from bin(z) up.
struct RoofGrid {
  double low = 0, step = 0.25;
  std::size_t size = 0;  // 0: no path enters the footprint
  std::size_t bin(double z) const {
    return std::min(size - 1, static_cast<std::size_t>(std::floor((z - low) / step)) + 1);
  }
  double roof(double k) const { return low + k * step; }
};

// A footprint's roof as the model sees it: a path of elevation el entering at z is blocked iff
// z < top - depth tan(el). depth 0 is the prism; a pitched roof whose ridge is `depth` metres
// in from the wall stops a low path that enters above the eaves but not a steep one.
struct Prism {
  double top = -INFINITY, depth = 0;
  bool blocks(float z, float tan_el) const { return top - depth * tan_el > z; }
  bool operator==(const Prism&) const = default;
};

struct RoofChoice {
  Prism roof;  // as the model uses it (no path: never blocks)
  double log_likelihood = -INFINITY;
  double flat_top = NAN;  // the best top at depth 0 (NaN: no depth 0 tried)
  RoofReading reading;
};

// The best top of one depth's profile: the middle of the highest plateau (the first one), and
// the interval within kInterval of it; a best top below or above every path is no reading.
RoofChoice choose_roof(const RoofGrid& g, const double* ll, double depth) {
  RoofChoice out;
  if (g.size == 0) return out;
  const auto best = static_cast<std::size_t>(std::max_element(ll, ll + g.size) - ll);
  std::size_t end = best;
  while (end + 1 < g.size && ll[end + 1] >= ll[best] - 1e-9) ++end;
  out.log_likelihood = ll[best];
  out.roof = {g.roof(0.5 * static_cast<double>(best + end)), depth};
  if (best == 0 || end + 1 == g.size) {
    if (best == 0) out.roof.top = g.roof(0);
    if (end + 1 == g.size) out.roof.top = INFINITY;
    return out;
  }
  std::size_t lo = best, hi = end;
  while (lo > 0 && ll[lo - 1] >= ll[best] - kInterval) --lo;
  while (hi + 1 < g.size && ll[hi + 1] >= ll[best] - kInterval) ++hi;
  out.reading = {out.roof.top, g.roof(static_cast<double>(lo)), g.roof(static_cast<double>(hi))};
  return out;
}

// The fit's state: every footprint's roof, and for every path how many roofs block it, kept
// up to date as roofs move, with each (epoch, candidate)'s sum of the blocked paths' log ratios.
// One roof's update then reads only the paths that enter that footprint.
class JointProblem {
 public:
  JointProblem(const Evidence& ev, std::size_t footprints, const JointSettings& st)
      : P_(static_cast<std::size_t>(ev.candidates)),
        depths_(st.roof_depths_m),
        inside_(ev.inside),
        candidate_(ev.candidate),
        tan_el_(ev.tan_el),
        entries_(footprints),
        groups_(footprints),
        grids_(footprints),
        roofs_(footprints) {
    const std::size_t paths = ev.candidate.size();
    path_epoch_.resize(paths);
    log_ratio_.resize(paths);
    exp_ratio_.resize(paths);
    std::vector<double> lo(footprints, INFINITY), hi(footprints, -INFINITY);
    for (std::size_t e = 0; e < ev.epochs; ++e)
      for (std::uint32_t p = ev.epoch_first[e]; p < ev.epoch_first[e + 1]; ++p) {
        path_epoch_[p] = static_cast<std::uint32_t>(e);
        log_ratio_[p] = ev.blocked_log_ratio[p];
        exp_ratio_[p] = std::exp(static_cast<double>(ev.blocked_log_ratio[p]));
        for (std::uint32_t k = ev.crossing_first[p]; k < ev.crossing_first[p + 1]; ++k) {
          const std::uint32_t f = ev.footprint[k];
          const float z = ev.height_m[k];
          if (entries_[f].empty() || path_epoch_[entries_[f].back().path()] != e)
            groups_[f].push_back(static_cast<std::uint32_t>(entries_[f].size()));
          entries_[f].push_back({p | (k > ev.crossing_first[p] ? 0x80000000u : 0u), z});
          lo[f] = std::min<double>(lo[f], z);
          hi[f] = std::max<double>(hi[f], z + depths_.back() * std::min(1.0f, tan_el_[p]));
        }
      }
    units_of_epoch_.resize(ev.epochs);
    for (std::size_t f = 0; f < footprints; ++f) {
      for (const std::uint32_t first : groups_[f])
        units_of_epoch_[path_epoch_[entries_[f][first].path()]].push_back(
            static_cast<std::uint32_t>(f));
      groups_[f].push_back(static_cast<std::uint32_t>(entries_[f].size()));
      if (entries_[f].empty()) continue;
      RoofGrid& g = grids_[f];
      g.step = st.step_m;
      g.low = std::floor(lo[f] / g.step) * g.step - g.step;
      g.size = static_cast<std::size_t>(std::floor((hi[f] - g.low) / g.step)) + 2;
    }
    // The first sweep's state: every path blocked by the first footprint it enters.
    blocked_sum_.assign(ev.epochs * P_, 0.0);
    for (std::size_t p = 0; p < paths; ++p)
      blocked_sum_[path_epoch_[p] * P_ + candidate_[p]] += log_ratio_[p];
  }

  std::size_t footprints() const { return grids_.size(); }
  bool seen(std::size_t f) const { return grids_[f].size > 0; }

  // The best roof of footprint f, the others held (first: in the first sweep's state), with a
  // Laplace prior of `prior_scale` metres around `prior_centre` when that is finite.
  RoofChoice best_roof(std::size_t f, bool first, double prior_centre = NAN,
                       double prior_scale = 1) const {
    const RoofGrid& g = grids_[f];
    if (g.size == 0) return {};
    const std::size_t D = depths_.size(), row = g.size + 1;
    using Steps = std::vector<double>;
    const std::vector<std::uint32_t>& groups = groups_[f];
    const Steps steps = tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, groups.size() - 1, 32), Steps(D * row, 0.0),
        [&](const tbb::blocked_range<std::size_t>& range, Steps acc) {
          Scratch scratch;
          for (std::size_t j = range.begin(); j != range.end(); ++j)
            add_epoch(f, groups[j], groups[j + 1], first, acc, scratch);
          return acc;
        },
        [](Steps x, const Steps& y) {
          for (std::size_t k = 0; k < x.size(); ++k) x[k] += y[k];
          return x;
        });
    RoofChoice best;
    double flat_top = NAN;
    std::vector<double> ll(g.size);
    for (std::size_t d = 0; d < D; ++d) {
      double sum = 0;
      for (std::size_t k = 0; k < g.size; ++k) ll[k] = sum += steps[d * row + k];
      if (std::isfinite(prior_centre))
        for (std::size_t k = 0; k < g.size; ++k)
          ll[k] -= std::abs(g.roof(static_cast<double>(k)) - prior_centre) / prior_scale;
      RoofChoice c = choose_roof(g, ll.data(), depths_[d]);
      if (depths_[d] == 0) flat_top = c.roof.top;
      if (c.log_likelihood > best.log_likelihood + 1e-9) best = c;  // the shallowest of equals
    }
    best.flat_top = flat_top;
    return best;
  }

  // Every roof at once (after the first sweep): the blocker counts and sums from scratch.
  void set_all(const std::vector<Prism>& roofs) {
    roofs_ = roofs;
    stale_.assign(footprints(), 1);
    blockers_.assign(path_epoch_.size(), 0);
    for (std::size_t f = 0; f < footprints(); ++f)
      for (const Entry& x : entries_[f])
        blockers_[x.path()] += roofs_[f].blocks(x.z, tan_el_[x.path()]);
    std::fill(blocked_sum_.begin(), blocked_sum_.end(), 0.0);
    for (std::size_t p = 0; p < path_epoch_.size(); ++p)
      if (blockers_[p] > 0) blocked_sum_[path_epoch_[p] * P_ + candidate_[p]] += log_ratio_[p];
  }

  // One roof moved: its paths' blocker counts and their epochs' sums follow, and every other
  // roof those epochs see must be looked at again (f's own profile does not depend on f).
  void set(std::size_t f, const Prism& roof) {
    for (const Entry& x : entries_[f]) {
      const int was = roofs_[f].blocks(x.z, tan_el_[x.path()]),
                is = roof.blocks(x.z, tan_el_[x.path()]);
      if (was == is) continue;
      for (const std::uint32_t u : units_of_epoch_[path_epoch_[x.path()]]) stale_[u] = 1;
      const bool before = blockers_[x.path()] > 0;
      blockers_[x.path()] = static_cast<std::uint8_t>(blockers_[x.path()] + is - was);
      if (before != (blockers_[x.path()] > 0))
        blocked_sum_[path_epoch_[x.path()] * P_ + candidate_[x.path()]] +=
            before ? -log_ratio_[x.path()] : log_ratio_[x.path()];
    }
    roofs_[f] = roof;
    stale_[f] = 0;
  }
  const Prism& roof(std::size_t f) const { return roofs_[f]; }
  // Whether anything f's profile reads has changed since f was last set or found unmoved.
  bool stale(std::size_t f) const { return stale_[f] != 0; }
  void fresh(std::size_t f) { stale_[f] = 0; }

 private:
  struct Entry {           // a path entering the footprint, at height z
    std::uint32_t tagged;  // the path; the top bit: it enters another footprint first
    float z;
    std::uint32_t path() const { return tagged & 0x7FFFFFFFu; }
    bool after_another() const { return (tagged >> 31) != 0; }
  };
  struct Event {
    std::size_t bin;
    std::uint32_t candidate;
    double exp_ratio;
  };
  struct Scratch {
    std::vector<double> weight, w;    // per candidate: exp(log-likelihood - reference)
    std::vector<std::uint32_t> free;  // entries whose path f alone may block
    std::vector<Event> events;
  };

  // One epoch's log-likelihood as a step function of footprint f's top, per depth, added to
  // `steps` as its increments. Entries [from, to) of f are the epoch's.
  void add_epoch(std::size_t f, std::uint32_t from, std::uint32_t to, bool first,
                 std::vector<double>& steps, Scratch& s) const {
    const std::uint32_t e = path_epoch_[entries_[f][from].path()];
    s.weight.assign(P_, 0.0);
    for (std::size_t c = 0; c < P_; ++c)
      s.weight[c] = inside_[e * P_ + c] ? -INFINITY : blocked_sum_[e * P_ + c];
    s.free.clear();
    for (std::uint32_t j = from; j < to; ++j) {
      const Entry& x = entries_[f][j];
      const std::uint32_t c = candidate_[x.path()];
      const bool blocked = first || blockers_[x.path()] > 0;
      const bool by_others =
          first ? x.after_another()
                : blockers_[x.path()] - static_cast<int>(roofs_[f].blocks(x.z, tan_el_[x.path()])) >
                      0;
      if (blocked && !by_others) s.weight[c] -= log_ratio_[x.path()];
      if (!by_others) s.free.push_back(j);
    }
    if (s.free.empty()) return;
    const double reference = *std::max_element(s.weight.begin(), s.weight.end());
    if (!std::isfinite(reference)) return;  // every candidate inside a footprint
    for (double& v : s.weight) v = std::exp(v - reference);
    const double start_sum = std::accumulate(s.weight.begin(), s.weight.end(), 0.0);
    const double start = std::log(start_sum);
    const RoofGrid& g = grids_[f];
    for (std::size_t d = 0; d < depths_.size(); ++d) {
      s.events.clear();
      for (const std::uint32_t j : s.free) {
        const Entry& x = entries_[f][j];
        s.events.push_back({g.bin(x.z + depths_[d] * tan_el_[x.path()]), candidate_[x.path()],
                            exp_ratio_[x.path()]});
      }
      std::sort(s.events.begin(), s.events.end(),
                [](const Event& a, const Event& b) { return a.bin < b.bin; });
      s.w = s.weight;
      double previous = start, scale = 0;  // log-likelihood = scale + log(sum)
      double sum = start_sum;
      double* row = steps.data() + d * (g.size + 1);
      for (std::size_t i = 0; i < s.events.size();) {
        const std::size_t bin = s.events[i].bin;
        bool exact = false;
        for (; i < s.events.size() && s.events[i].bin == bin; ++i) {
          double& w = s.w[s.events[i].candidate];
          const double before = w;
          w *= s.events[i].exp_ratio;
          // Updated in place unless a dominant term shrinks (then the difference would cancel).
          if (before > 0.5 * sum)
            exact = true;
          else
            sum += w - before;
        }
        if (exact) sum = std::accumulate(s.w.begin(), s.w.end(), 0.0);
        const double now = scale + std::log(sum);
        row[bin] += now - previous;
        previous = now;
        if (sum < 1e-100 || sum > 1e100) {  // an epoch of many signals: keep w representable
          for (double& v : s.w) v /= sum;
          scale += std::log(sum);
          sum = 1;
        }
      }
    }
  }

  std::size_t P_;
  std::vector<double> depths_;
  const std::vector<std::uint8_t>& inside_;
  const std::vector<std::uint16_t>& candidate_;
  const std::vector<float>& tan_el_;
  std::vector<std::uint32_t> path_epoch_;
  std::vector<double> log_ratio_,
      exp_ratio_;                            // per path: log and ratio P(z | blocked) / P(z | free)
  std::vector<std::vector<Entry>> entries_;  // per footprint, in path order
  std::vector<std::vector<std::uint32_t>>
      groups_;  // per footprint: its epochs' first entries + end
  std::vector<RoofGrid> grids_;
  std::vector<Prism> roofs_;
  std::vector<std::vector<std::uint32_t>> units_of_epoch_;
  std::vector<std::uint8_t> stale_;     // per footprint
  std::vector<std::uint8_t> blockers_;  // per path
  std::vector<double> blocked_sum_;     // per (epoch, candidate)
};

// Gauss-Seidel sweeps over the units in order, from the problem's state, until none moves.
int sweep(JointProblem& problem, std::vector<RoofChoice>& choice, int max_sweeps,
          const std::vector<double>& prior_centre, double prior_scale) {
  int sweeps = 0;
  std::size_t moved = 1;
  while (moved > 0 && sweeps < max_sweeps) {
    moved = 0;
    for (std::size_t u = 0; u < problem.footprints(); ++u) {
      if (!problem.seen(u) || !problem.stale(u)) continue;
      RoofChoice c =
          problem.best_roof(u, false, prior_centre.empty() ? NAN : prior_centre[u], prior_scale);
      if (!(c.roof == problem.roof(u))) {
        ++moved;
        problem.set(u, c.roof);
      } else {
        problem.fresh(u);
      }
      choice[u] = std::move(c);
    }
    ++sweeps;
  }
  if (moved > 0) log::warn("heights: joint: roofs still moving after {} sweeps", sweeps);
  return sweeps;
}

}  // namespace

JointFit fit_joint_roofs(const gnss::MapObservations& obs, const raster::BuildingSet& buildings,
                         const SignalSettings& signals, const JointSettings& st,
                         kernels::Backend& backend) {
  st.validate();
  const std::size_t F = buildings.buildings.size();
  auto clock = std::chrono::steady_clock::now();
  const auto lap = [&] {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - clock).count();
    clock = now;
    return s;
  };
  Evidence ev = gather_evidence(obs, buildings, signals, st, backend);
  JointFit fit;
  fit.seconds.push_back(lap());
  fit.epochs = ev.epochs;
  const auto P = static_cast<std::size_t>(ev.candidates);
  for (std::size_t e = 0; e < ev.epochs; ++e) {
    std::size_t in = 0;
    for (std::size_t c = 0; c < P; ++c) in += ev.inside[e * P + c];
    fit.positions_inside += in;
    fit.epochs_inside += in == P;
  }
  fit.clutter = ev.clutter;
  std::vector<RoofChoice> choice(F);
  {
    JointProblem problem(ev, F, st);
    // First sweep: every roof from the first-footprint state, all at once.
    tbb::parallel_for(std::size_t{0}, F,
                      [&](std::size_t f) { choice[f] = problem.best_roof(f, true); });
    std::vector<Prism> roofs(F);
    for (std::size_t f = 0; f < F; ++f) roofs[f] = choice[f].roof;
    problem.set_all(roofs);
    fit.sweeps = 1 + sweep(problem, choice, st.max_sweeps - 1, {}, 1);
  }
  for (const RoofChoice& c : choice) {
    fit.roofs.push_back(c.reading);
    fit.depth_m.push_back(c.roof.depth);
  }
  fit.seconds.push_back(lap());
  if (!(st.cell_m > 0)) return fit;
  // Cells: each starts at its footprint's flat roof, which is also its prior's centre.
  std::vector<raster::PlanPolygon> polygons;
  for (const raster::Building& b : buildings.buildings)
    polygons.push_back(raster::make_plan_polygon(b.rings));
  // A path is followed through a footprint's cells until it is kCellHeadroom above the
  // footprint's roof: a cell roof that high would take far more evidence than its prior allows
  // (on large blocks the cells of every path otherwise run to gigabytes).
  std::vector<double> ceiling(F, INFINITY);
  for (std::size_t f = 0; f < F; ++f) {
    const double top = std::max(std::isfinite(choice[f].flat_top) ? choice[f].flat_top : -INFINITY,
                                choice[f].roof.top);
    if (std::isfinite(top)) ceiling[f] = top + kCellHeadroom;
  }
  Cells cells = split_into_cells(std::move(ev), polygons, ceiling, st.cell_m);
  fit.seconds.push_back(lap());
  const std::size_t U = cells.footprint.size();
  JointSettings flat = st;
  flat.roof_depths_m = {0};
  JointProblem problem(cells.evidence, U, flat);
  // The problem holds the crossings as its own entries.
  std::vector<std::uint32_t>().swap(cells.evidence.footprint);
  std::vector<float>().swap(cells.evidence.height_m);
  std::vector<double> centre(U);
  std::vector<Prism> start(U);
  for (std::size_t u = 0; u < U; ++u) {
    const RoofChoice& c = choice[cells.footprint[u]];
    centre[u] = std::isfinite(c.flat_top) ? c.flat_top : NAN;
    start[u] = {std::isfinite(c.flat_top) ? c.flat_top : c.roof.top, 0};
  }
  problem.set_all(start);
  std::vector<RoofChoice> cell_choice(U);
  for (std::size_t u = 0; u < U; ++u) cell_choice[u].roof = start[u];
  fit.cell_sweeps = sweep(problem, cell_choice, st.max_sweeps, centre, st.cell_prior_m);
  std::vector<std::vector<double>> tops(F);
  for (std::size_t u = 0; u < U; ++u) {
    const double top = problem.roof(u).top;
    if (std::isfinite(top)) tops[cells.footprint[u]].push_back(top);
  }
  fit.cells = U;
  for (std::size_t f = 0; f < F; ++f) {
    RoofReading& r = fit.roofs[f];
    if (!std::isfinite(r.roof_m) || tops[f].empty()) continue;
    r.roof_m = raster::percentile(tops[f], st.roof_percentile);
    r.low_m = std::min(r.low_m, r.roof_m);
    r.high_m = std::max(r.high_m, r.roof_m);
  }
  fit.seconds.push_back(lap());
  return fit;
}

}  // namespace umbra::mapping

#include "mapping/joint_roofs.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <numeric>

#include "core/error.hpp"
#include "core/log.hpp"
#include "mapping/joint_clutter.hpp"
#include "mapping/joint_evidence.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"

namespace umbra::mapping {

void JointSettings::validate() const {
  if (!(position_sigma_m >= 0 && position_sigma_m <= 100))
    fail("--position-sigma {} must be in [0, 100] m", position_sigma_m);
  for (std::size_t i = 0; i < row_sigma_h_m.size(); ++i)
    if (!(row_sigma_h_m[i] >= 0 && row_sigma_h_m[i] <= 100))
      fail("joint: observation {}: receiver sigma {} is not in [0, 100] m", i + 1,
           row_sigma_h_m[i]);
  if (position_samples < 1 || position_samples > 256)
    fail("--position-samples {} must be in 1..256", position_samples);
  if (!(step_m >= 0.01 && step_m <= 5)) fail("--step {} must be in [0.01, 5] m", step_m);
  if (max_sweeps < 1) fail("joint: at least one sweep");
  if (roof_depths_m.empty() || !std::is_sorted(roof_depths_m.begin(), roof_depths_m.end()) ||
      !(roof_depths_m.front() >= 0 && roof_depths_m.back() <= 50))
    fail("--roof-depths must ascend within [0, 50] m");
  sensor.validate("the sensor model");
  if (!(clutter_margin_m >= 0 && clutter_margin_m <= 100))
    fail("--clutter-margin {} must be in [0, 100] m", clutter_margin_m);
  if (clutter_map) clutter_voxel.validate();
}

namespace {

constexpr double kInterval = 1.92;      // half the chi-squared(1) 95 % quantile
constexpr double kCellHeadroom = 20.0;  // m above a footprint's roof: its cells stop there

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
  JointProblem(const JointEvidence& ev, std::size_t footprints, const JointSettings& st)
      : P_(static_cast<std::size_t>(ev.candidates)),
        depths_(st.roof_depths_m),
        inside_(ev.inside),
        candidate_(ev.candidate),
        tan_el_(ev.tan_el),
        log_ratio_(ev.blocked_log_ratio),
        entries_(footprints),
        groups_(footprints),
        grids_(footprints),
        roofs_(footprints) {
    const std::size_t paths = ev.candidate.size();
    path_epoch_.resize(paths);
    exp_ratio_.resize(paths);
    std::vector<double> lo(footprints, INFINITY), hi(footprints, -INFINITY);
    {  // Exact sizes: on large blocks the cells' entries are most of the fit's memory.
      std::vector<std::size_t> count(footprints, 0);
      for (const std::uint32_t f : ev.footprint) ++count[f];
      for (std::size_t f = 0; f < footprints; ++f) entries_[f].reserve(count[f]);
    }
    for (std::size_t e = 0; e < ev.epochs; ++e)
      for (std::uint32_t p = ev.epoch_first[e]; p < ev.epoch_first[e + 1]; ++p) {
        path_epoch_[p] = static_cast<std::uint32_t>(e);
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
  // Per path: log P(z | blocked) - log P(z | free) (the evidence's), and its exponential.
  const std::vector<float>& log_ratio_;
  std::vector<double> exp_ratio_;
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
                         kernels::Backend& backend, const voxel::HeightRaster* clutter_map) {
  st.validate();
  const std::size_t F = buildings.buildings.size();
  auto clock = std::chrono::steady_clock::now();
  const auto lap = [&] {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - clock).count();
    clock = now;
    return s;
  };
  std::vector<raster::PlanPolygon> polygons;
  for (const raster::Building& b : buildings.buildings)
    polygons.push_back(raster::make_plan_polygon(b.rings));
  JointFit fit;
  std::vector<std::uint8_t> under_clutter;
  if (st.clutter_map) {
    voxel::FootprintRoofs built;
    if (!clutter_map) {
      built = voxel::footprint_roofs(obs, polygons, st.clutter_voxel, backend);
      clutter_map = &built.heights;
    }
    under_clutter = paths_under_clutter(obs, *clutter_map, polygons, st.clutter_margin_m);
    for (const std::uint8_t u : under_clutter) fit.signals_under_map += u;
    fit.seconds.push_back(lap());
  }
  JointEvidence ev = gather_joint_evidence(obs, buildings, signals, st, backend, under_clutter);
  fit.seconds.push_back(lap());
  fit.epochs = ev.epochs;
  fit.candidates = ev.candidates;
  const auto P = static_cast<std::size_t>(ev.candidates);
  for (std::size_t e = 0; e < ev.epochs; ++e) {
    std::size_t in = 0;
    for (std::size_t c = 0; c < P; ++c) in += ev.inside[e * P + c];
    fit.positions_inside += in;
    fit.epochs_inside += in == P;
  }
  fit.clutter.assign(ev.clutter.begin(), ev.clutter.begin() + kClutterBands);
  fit.clutter_under_map.assign(ev.clutter.begin() + kClutterBands, ev.clutter.end());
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
  // A path is followed through a footprint's cells until it is kCellHeadroom above the
  // footprint's roof: a cell roof that high would take far more evidence than its prior allows
  // (on large blocks the cells of every path otherwise run to gigabytes).
  std::vector<double> ceiling(F, INFINITY);
  for (std::size_t f = 0; f < F; ++f) {
    const double top = std::max(std::isfinite(choice[f].flat_top) ? choice[f].flat_top : -INFINITY,
                                choice[f].roof.top);
    if (std::isfinite(top)) ceiling[f] = top + kCellHeadroom;
  }
  JointCells cells = split_joint_cells(std::move(ev), polygons, ceiling, st.cell_m);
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

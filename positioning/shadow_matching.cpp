#include "positioning/shadow_matching.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "kernels/sem_settings.hpp"

namespace umbra::positioning {

void ShadowSettings::validate() const {
  if (!(grid_m >= 0.1 && grid_m <= 100)) fail("--grid {} m: use 0.1 to 100 m", grid_m);
  if (!(search_m >= grid_m && search_m <= 5000))
    fail("--search {} m: use --grid ({}) to 5000 m", search_m, grid_m);
  if (search_m / grid_m > 2000) fail("--search / --grid gives over 2000 x 2000 candidates");
  if (!(cn0_high_dbhz > cn0_low_dbhz))
    fail("--cn0-high {} must exceed --cn0-low {}", cn0_high_dbhz, cn0_low_dbhz);
  if (!(p_min > 0 && p_min < p_max && p_max < 1))
    fail("--p-min {} and --p-max {}: need 0 < p-min < p-max < 1", p_min, p_max);
  if (!(p_missing > 0 && p_missing < 1)) fail("--p-missing {} must lie in (0, 1)", p_missing);
  if (top < 1) fail("--top must be >= 1");
  if (!(fix_sigma_m >= 0) || !(decorrelation_s >= 0))
    fail("--fix-sigma and --decorrelation must be >= 0");
}

namespace {

using Clock = std::chrono::steady_clock;

// Per signal: the azimuth index and the two log-likelihoods.
struct SignalTerm {
  int az = 0;
  double el = 0, if_visible = 0, if_blocked = 0;
};

double p_visible(const EpochSignal& sig, const ShadowSettings& s) {
  if (!sig.received) return s.p_missing;
  if (s.score == ShadowScore::binary)
    return std::isfinite(sig.cn0_dbhz) && sig.cn0_dbhz >= s.binary_threshold_dbhz ? s.p_max
                                                                                  : s.p_min;
  if (!std::isfinite(sig.cn0_dbhz)) return 0.5;  // received, strength unknown: no evidence
  const double t =
      std::clamp((sig.cn0_dbhz - s.cn0_low_dbhz) / (s.cn0_high_dbhz - s.cn0_low_dbhz), 0.0, 1.0);
  return s.p_min + t * (s.p_max - s.p_min);
}

std::vector<SignalTerm> terms_of(std::span<const EpochSignal> signals, int azimuth_count,
                                 double step_deg, const ShadowSettings& s) {
  std::vector<SignalTerm> out;
  for (const EpochSignal& sig : signals) {
    if (sig.el_deg < s.cutoff_deg) continue;
    const double p = p_visible(sig, s);
    out.push_back({kernels::nearest_azimuth_index(sig.grid_az_deg, step_deg, azimuth_count),
                   sig.el_deg, std::log(p), std::log1p(-p)});
  }
  return out;
}

double score_of(const std::uint8_t* boundary, std::span<const SignalTerm> terms) {
  double ll = 0;
  for (const SignalTerm& t : terms)
    ll += t.el > boundary_elevation_deg(boundary[t.az]) ? t.if_visible : t.if_blocked;
  return ll;
}

struct Candidate {
  std::int64_t i = 0, j = 0;
  double x = 0, y = 0, z = 0;
  const std::uint8_t* boundary = nullptr;
};

struct Epoch {
  gnss::GpsSeconds time = 0;
  double fix_x = 0, fix_y = 0;
  std::vector<EpochSignal> signals;
};

class CandidateMaker {
 public:
  CandidateMaker(BoundarySource& source, const ShadowSettings& s) : source_(source), s_(s) {}
  const Lattice& lattice() const { return source_.lattice(); }

  std::vector<Candidate> around(double cx, double cy) {
    const Lattice& l = source_.lattice();
    const Lattice::Range r = l.square(cx, cy, s_.search_m);
    std::vector<std::pair<std::int64_t, std::int64_t>> cells;
    for (std::int64_t j = r.j0; j <= r.j1; ++j)
      for (std::int64_t i = r.i0; i <= r.i1; ++i) cells.emplace_back(i, j);
    const auto found = source_.candidates(cells);
    std::vector<Candidate> out;
    for (std::size_t k = 0; k < cells.size(); ++k)
      if (found[k].boundary)
        out.push_back({cells[k].first, cells[k].second, l.x(cells[k].first), l.y(cells[k].second),
                       found[k].z, found[k].boundary});
    return out;
  }

 private:
  BoundarySource& source_;
  const ShadowSettings& s_;
};

// Estimate from log posteriors: arg-max, or the posterior-weighted mean of the top candidates.
TrackPoint estimate_of(const std::vector<Candidate>& c, const std::vector<double>& lp,
                       const ShadowSettings& s) {
  TrackPoint p;
  const std::size_t best =
      static_cast<std::size_t>(std::max_element(lp.begin(), lp.end()) - lp.begin());
  p.x = c[best].x, p.y = c[best].y, p.z = c[best].z, p.score = lp[best];
  if (s.estimate == ShadowEstimate::mean) {
    std::vector<std::size_t> order(c.size());
    std::iota(order.begin(), order.end(), 0);
    const std::size_t k = std::min<std::size_t>(static_cast<std::size_t>(s.top), c.size());
    std::partial_sort(
        order.begin(), order.begin() + static_cast<std::ptrdiff_t>(k), order.end(),
        [&](std::size_t a, std::size_t b) { return lp[a] > lp[b] || (lp[a] == lp[b] && a < b); });
    double w_sum = 0, x = 0, y = 0, z = 0;
    for (std::size_t n = 0; n < k; ++n) {
      const double w = std::exp(lp[order[n]] - lp[best]);
      w_sum += w, x += w * c[order[n]].x, y += w * c[order[n]].y, z += w * c[order[n]].z;
    }
    p.x = x / w_sum, p.y = y / w_sum, p.z = z / w_sum;
  }
  return p;
}

void normalise(std::vector<double>& lp) {
  const double top = *std::max_element(lp.begin(), lp.end());
  double sum = 0;
  for (double v : lp) sum += std::exp(v - top);
  const double norm = top + std::log(sum);
  for (double& v : lp) v -= norm;
}

// The raster of one candidate set's posterior: the bounding box of its lattice cells.
raster::Georef lattice_georef(const std::vector<Candidate>& c, const Lattice& l,
                              const std::string& crs, std::int64_t& i0, std::int64_t& j1) {
  i0 = c.front().i, j1 = c.front().j;
  std::int64_t i1 = i0, j0 = j1;
  for (const Candidate& k : c)
    i0 = std::min(i0, k.i), i1 = std::max(i1, k.i), j0 = std::min(j0, k.j), j1 = std::max(j1, k.j);
  raster::Georef g;
  g.width = i1 - i0 + 1;
  g.height = j1 - j0 + 1;
  g.transform = {l.x(i0) - l.spacing / 2, l.spacing, l.y(j1) + l.spacing / 2, l.spacing};
  g.crs_wkt = crs;
  return g;
}

std::vector<float> posterior_band(const std::vector<Candidate>& c, const std::vector<double>& lp,
                                  const raster::Georef& g, std::int64_t i0, std::int64_t j1) {
  std::vector<float> band(static_cast<std::size_t>(g.width * g.height), NAN);
  for (std::size_t k = 0; k < c.size(); ++k)
    band[static_cast<std::size_t>((j1 - c[k].j) * g.width + (c[k].i - i0))] =
        static_cast<float>(std::exp(lp[k]));
  return band;
}

// The predict step: the previous posterior spread by a Gaussian of `sigma_m`, read at the new
// candidates (a floor keeps every candidate reachable after a bad epoch).
std::vector<double> predicted_prior(const std::vector<Candidate>& before,
                                    const std::vector<double>& lp_before,
                                    const std::vector<Candidate>& now, double sigma_cells) {
  std::int64_t i0 = now.front().i, i1 = i0, j0 = now.front().j, j1 = j0;
  for (const auto* set : {&before, &now})
    for (const Candidate& c : *set)
      i0 = std::min(i0, c.i), i1 = std::max(i1, c.i), j0 = std::min(j0, c.j),
      j1 = std::max(j1, c.j);
  const int w = static_cast<int>(i1 - i0 + 1), h = static_cast<int>(j1 - j0 + 1);
  cv::Mat p(h, w, CV_64F, cv::Scalar(0));
  for (std::size_t k = 0; k < before.size(); ++k)
    p.at<double>(static_cast<int>(before[k].j - j0), static_cast<int>(before[k].i - i0)) =
        std::exp(lp_before[k]);
  const double sigma = std::clamp(sigma_cells, 0.5, 200.0);
  const int radius = static_cast<int>(std::ceil(3 * sigma));
  cv::Mat spread;
  cv::GaussianBlur(p, spread, cv::Size(2 * radius + 1, 2 * radius + 1), sigma, sigma,
                   cv::BORDER_CONSTANT);
  double top = 0;
  cv::minMaxLoc(spread, nullptr, &top);
  const double floor = std::max(top, 1e-300) * 1e-6;
  std::vector<double> prior(now.size());
  for (std::size_t k = 0; k < now.size(); ++k)
    prior[k] = std::log(
        spread.at<double>(static_cast<int>(now[k].j - j0), static_cast<int>(now[k].i - i0)) +
        floor);
  return prior;
}

void split_along_street(TrackPoint& p, const ShadowSettings& s) {
  if (!s.street_azimuth_deg) return;
  const double a = *s.street_azimuth_deg * std::numbers::pi / 180;  // clockwise from grid north
  const double dx = p.x - p.fix_x, dy = p.y - p.fix_y;
  p.along_m = dx * std::sin(a) + dy * std::cos(a);
  p.cross_m = dx * std::cos(a) - dy * std::sin(a);
}

}  // namespace

double epoch_log_likelihood(const std::uint8_t* boundary, int azimuth_count, double step_deg,
                            std::span<const EpochSignal> signals, const ShadowSettings& s) {
  const auto terms = terms_of(signals, azimuth_count, step_deg, s);
  return score_of(boundary, terms);
}

ShadowRun shadow_match(const gnss::MapObservations& obs, const gnss::ReceiverColumn& receivers,
                       BoundarySource& store, const ShadowSettings& s, LikelihoodKeep keep) {
  s.validate();
  if (!receivers.empty() && receivers.index.size() != obs.size())
    fail("the receiver column has {} rows, the table {}", receivers.index.size(), obs.size());
  const std::size_t receiver_count = receivers.empty() ? 1 : receivers.names.size();
  std::vector<std::map<gnss::GpsSeconds, Epoch>> epochs(receiver_count);
  for (std::size_t k = 0; k < obs.size(); ++k) {
    Epoch& e = epochs[receivers.empty() ? 0 : receivers.index[k]][obs.time[k]];
    e.time = obs.time[k];
    e.fix_x = obs.receiver_x(k), e.fix_y = obs.receiver_y(k);
    e.signals.push_back({obs.grid_az_deg[k], obs.el_deg[k], obs.cn0_dbhz[k], obs.received[k] != 0});
  }
  ShadowRun run;
  CandidateMaker maker(store, s);
  const int az_count = store.azimuth_count();
  const double step = store.azimuth_step_deg();
  for (std::size_t r = 0; r < receiver_count; ++r) {
    if (epochs[r].empty()) continue;
    const std::string name = receivers.empty() ? "1" : receivers.names[r];
    // Static or moving: the spread of the reported fixes around their median.
    std::vector<double> xs, ys;
    for (const auto& [t, e] : epochs[r]) xs.push_back(e.fix_x), ys.push_back(e.fix_y);
    const auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    const double mx = median(xs), my = median(ys);
    double ss = 0;
    for (std::size_t k = 0; k < xs.size(); ++k)
      ss += (xs[k] - mx) * (xs[k] - mx) + (ys[k] - my) * (ys[k] - my);
    const bool stationary = s.motion == ShadowMotion::stationary ||
                            (s.motion == ShadowMotion::automatic &&
                             std::sqrt(ss / static_cast<double>(xs.size())) < s.static_radius_m);
    const bool keep_likelihood = r == 0 && keep != LikelihoodKeep::none;
    const bool every_epoch = keep == LikelihoodKeep::every_epoch;
    std::vector<Candidate> candidates;
    std::vector<double> lp;
    gnss::GpsSeconds last_time = 0;
    raster::Georef grid;
    std::int64_t gi0 = 0, gj1 = 0;
    for (const auto& [t, e] : epochs[r]) {
      // A static receiver keeps the candidates of its first fix; a moving one's follow the fix.
      const bool new_candidates = candidates.empty() || !stationary;
      std::vector<Candidate> fresh;
      if (new_candidates) {
        fresh = maker.around(e.fix_x, e.fix_y);
        if (fresh.empty())
          fail(
              "receiver {}: no candidate position within {} m of the fix ({:.1f}, {:.1f}) at "
              "GPS {:.1f} (outside the DSM, nodata, or all buildings)",
              name, s.search_m / 2, e.fix_x, e.fix_y, t);
      }
      const std::vector<Candidate>& now = new_candidates ? fresh : candidates;
      const auto start = Clock::now();
      const auto terms = terms_of(e.signals, az_count, step, s);
      std::vector<double> ll(now.size());
      for (std::size_t k = 0; k < now.size(); ++k) ll[k] = score_of(now[k].boundary, terms);
      const auto fix_term = [&](const Candidate& c) {
        if (!(s.fix_sigma_m > 0)) return 0.0;
        const double dx = c.x - e.fix_x, dy = c.y - e.fix_y;
        return -(dx * dx + dy * dy) / (2 * s.fix_sigma_m * s.fix_sigma_m);
      };
      if (candidates.empty()) {
        lp = ll;
        for (std::size_t k = 0; k < lp.size(); ++k) lp[k] += fix_term(now[k]);
      } else if (stationary) {
        const double weight =
            s.decorrelation_s > 0 ? std::min(1.0, (t - last_time) / s.decorrelation_s) : 1.0;
        for (std::size_t k = 0; k < lp.size(); ++k) lp[k] += weight * ll[k];
      } else {
        const double sigma_m = std::max(s.grid_m, s.speed_mps * std::max(0.0, t - last_time));
        lp = predicted_prior(candidates, lp, now, sigma_m / s.grid_m);
        for (std::size_t k = 0; k < lp.size(); ++k) lp[k] += ll[k] + fix_term(now[k]);
      }
      if (new_candidates) candidates = std::move(fresh);
      last_time = t;
      // Static: the accumulated log-likelihood; moving: the log posterior (normalised).
      std::vector<double> post = lp;
      normalise(post);
      if (!stationary) lp = post;
      TrackPoint p = estimate_of(candidates, stationary ? lp : post, s);
      run.scoring_seconds += seconds_since(start);
      p.receiver = name;
      p.time = t;
      p.fix_x = e.fix_x, p.fix_y = e.fix_y;
      p.candidates = candidates.size();
      p.satellites = terms.size();
      p.stationary = stationary;
      split_along_street(p, s);
      run.track.push_back(p);
      ++run.epochs;
      if (keep_likelihood) {
        if (!run.likelihood || !stationary) {
          grid = lattice_georef(candidates, maker.lattice(), store.crs_wkt(), gi0, gj1);
          run.likelihood = LikelihoodRaster{grid, {}};
        }
        auto band = posterior_band(candidates, post, grid, gi0, gj1);
        if (every_epoch && stationary)
          run.likelihood->bands.push_back(std::move(band));
        else
          run.likelihood->bands = {std::move(band)};
      }
    }
    if (keep_likelihood && every_epoch && !stationary)
      log::warn(
          "receiver {} moves: --every-epoch keeps only the last epoch (the grid follows "
          "the fix)",
          name);
  }
  run.boundaries = store.computed();
  run.boundary_seconds = store.seconds;
  return run;
}

}  // namespace umbra::positioning

#include "mapping/building_heights.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.hpp"
#include "mapping/logistic_curve.hpp"
#include "sampling/logistic.hpp"

namespace umbra::mapping {
namespace {

// 4PL-B (Lines & Basiri 2021) on one footprint: label the signals with a C/N0 classifier,
// fit P(LOS | height) by bounded binomial likelihood, relabel the signals by the fitted roof
// (above it: LOS), retrain the classifier (logistic in C/N0) on those labels, and repeat.
HeightCurve logistic_b(const HeightSamples& s, const HeightSettings& settings) {
  HeightCurve best;
  if (s.size() == 0) return best;
  std::vector<double> sorted = s.cn0_dbhz;
  std::sort(sorted.begin(), sorted.end());
  const double p10 = sorted[sorted.size() / 10], p90 = sorted[sorted.size() * 9 / 10];
  // The first classifier: a logistic from the 10th to the 90th percentile of this footprint's
  // C/N0 (the published code starts from a fixed threshold; per footprint is scale-free).
  double intercept = -0.5 * (p10 + p90) * 8.0 / std::max(p90 - p10, 1.0);
  double slope = 8.0 / std::max(p90 - p10, 1.0);
  double previous = NAN;
  HeightProfile profile = bin_samples(s, settings.step_m);  // its grid; refilled with labels
  for (int it = 0; it < settings.logistic_b_iterations; ++it) {
    std::vector<double> p_los(s.size());
    for (std::size_t i = 0; i < s.size(); ++i)
      p_los[i] = 1.0 / (1.0 + std::exp(-(intercept + slope * s.cn0_dbhz[i])));
    rebin(profile, s.height_m, p_los, nullptr);
    const auto fit = fit_logistic_binomial(profile);
    if (!fit) break;
    best = logistic_curve(*fit, profile);
    const double h = fit->corrected_height();
    if (std::abs(h - previous) < 0.05) break;
    previous = h;
    // Retrain the classifier on the map's labels, grouped by C/N0 to 0.1 dB-Hz.
    std::map<long, sampling::BinomialRow> groups;
    for (std::size_t i = 0; i < s.size(); ++i) {
      sampling::BinomialRow& row = groups[std::lround(s.cn0_dbhz[i] * 10)];
      row.x = std::lround(s.cn0_dbhz[i] * 10) / 10.0;
      row.trials += 1;
      row.successes += s.height_m[i] > h ? 1 : 0;
    }
    std::vector<sampling::BinomialRow> rows;
    for (const auto& [key, row] : groups) rows.push_back(row);
    try {
      const sampling::LogisticFit classifier = sampling::fit_logistic(rows);
      if (!(classifier.slope > 0)) break;  // stronger signals must be likelier LOS
      intercept = classifier.intercept, slope = classifier.slope;
    } catch (const Error&) {
      break;  // all one class, or no separation: keep the last classifier
    }
  }
  return best;
}

struct Pass {
  std::vector<std::vector<std::uint32_t>> crossings_of;  // per footprint: indices into crossings
  std::vector<std::uint32_t> path_of;                    // per crossing
};

Pass index_crossings(const FootprintSignals& sig) {
  Pass p;
  p.crossings_of.resize(sig.perimeter_length_m.size());
  p.path_of.resize(sig.crossings.size());
  for (std::size_t path = 0; path + 1 < sig.first.size(); ++path)
    for (std::uint32_t c = sig.first[path]; c < sig.first[path + 1]; ++c) {
      p.path_of[c] = static_cast<std::uint32_t>(path);
      p.crossings_of[sig.crossings[c].footprint].push_back(c);
    }
  return p;
}

// The samples of footprint f: its crossings that `keep` accepts.
template <class Keep>
HeightSamples samples_of(const FootprintSignals& sig, const Pass& pass, std::size_t f, Keep keep) {
  HeightSamples s;
  s.perimeter_length_m = sig.perimeter_length_m[f];
  for (const std::uint32_t c : pass.crossings_of[f]) {
    if (!keep(c)) continue;
    const Crossing& x = sig.crossings[c];
    s.height_m.push_back(x.height_m);
    s.cn0_dbhz.push_back(sig.cn0_dbhz[pass.path_of[c]]);
    s.perimeter_m.push_back(x.perimeter_m);
  }
  return s;
}

}  // namespace

std::string method_name(HeightMethod m) {
  switch (m) {
    case HeightMethod::edge:
      return "edge";
    case HeightMethod::logistic:
      return "4pl";
    case HeightMethod::lowess:
      return "lowess";
    case HeightMethod::spline:
      return "spline";
    case HeightMethod::logistic_b:
      return "4plb";
    case HeightMethod::voxel:
      return "voxel";
    case HeightMethod::joint:
      return "joint";
  }
  return "?";
}

bool reads_footprint_signals(HeightMethod m) {
  return m != HeightMethod::voxel && m != HeightMethod::joint;
}

std::vector<HeightMethod> parse_methods(const std::string& text) {
  std::vector<HeightMethod> out;
  const auto add = [&](HeightMethod m) {
    if (std::find(out.begin(), out.end(), m) == out.end()) out.push_back(m);
  };
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string name = text.substr(start, end - start);
    if (name == "all") {
      for (const HeightMethod m : {HeightMethod::edge, HeightMethod::logistic, HeightMethod::lowess,
                                   HeightMethod::spline, HeightMethod::logistic_b})
        add(m);
    } else if (name == "edge") {
      add(HeightMethod::edge);
    } else if (name == "4pl" || name == "4pl_inflection") {
      add(HeightMethod::logistic);
    } else if (name == "lowess") {
      add(HeightMethod::lowess);
    } else if (name == "spline") {
      add(HeightMethod::spline);
    } else if (name == "4plb") {
      add(HeightMethod::logistic_b);
    } else if (name == "voxel") {
      add(HeightMethod::voxel);
    } else if (name == "joint") {
      add(HeightMethod::joint);
    } else {
      fail(
          "--method '{}' is unknown (edge, 4pl, lowess, spline, 4plb, voxel, joint, all, or a "
          "comma list)",
          name);
    }
    start = end + 1;
  }
  return out;
}

std::vector<std::string> reading_names(HeightMethod m) {
  if (m == HeightMethod::logistic) return {"4pl", "4pl_inflection"};
  return {method_name(m)};
}

// The heights of reading_names(m) in a curve; one outside the heights the signals cover (the
// curve's grid) is no reading: the 4PL's c - 1.5 / b of a shallow fit lands tens of metres
// below the ground.
std::vector<double> readings_of(HeightMethod m, const HeightCurve& c) {
  std::vector<double> r = m == HeightMethod::logistic
                              ? std::vector<double>{c.height_m, c.inflection_m}
                              : std::vector<double>{c.height_m};
  for (double& h : r)
    if (c.x.empty() || h < c.x.front() || h > c.x.back()) h = NAN;
  return r;
}

Occluders parse_occluders(const std::string& text) {
  if (text == "estimated") return Occluders::estimated;
  if (text == "first") return Occluders::first;
  if (text == "ignore") return Occluders::ignore;
  fail("--occluders '{}' is unknown (estimated, first, ignore)", text);
}

void HeightSettings::validate() const {
  if (methods.empty()) fail("heights: no --method");
  if (!(step_m >= 0.01 && step_m <= 5)) fail("--step {} must be in [0.01, 5] m", step_m);
  if (!(lowess.span > 0 && lowess.span <= 1)) fail("--span {} must be in (0, 1]", lowess.span);
  if (lowess.degree < 1 || lowess.degree > 3) fail("--lowess-degree must be 1, 2 or 3");
  if (lowess.robustness_iterations < 0 || lowess.robustness_iterations > 20)
    fail("--robustness-iterations must be in 0..20");
  if (bootstrap < 0 || bootstrap > 10000) fail("--bootstrap {} must be in 0..10000", bootstrap);
  if (min_signals < 8) fail("--min-signals {} must be at least 8", min_signals);
  if (!(occluder_margin_m >= 0 && occluder_margin_m <= 50))
    fail("--occluder-margin must be in [0, 50] m");
  composite.validate();
}

HeightCurve estimate_curve(HeightMethod method, const HeightSamples& s, const HeightSettings& st) {
  switch (method) {
    case HeightMethod::edge:
      return edge_profile(composite_of(s, st.composite));
    case HeightMethod::logistic: {
      const HeightProfile profile = bin_samples(s, st.step_m);
      const auto fit = fit_logistic_least_squares(profile);
      if (!fit) return {};
      HeightCurve c = logistic_curve(*fit, profile);
      c.inflection_m = fit->c;
      return c;
    }
    case HeightMethod::lowess: {
      LowessSettings l = st.lowess;
      l.step_m = st.step_m;
      return lowess(s, l);
    }
    case HeightMethod::spline: {
      SplineSettings sp = st.spline;
      sp.step_m = st.step_m;
      return regression_spline(s, sp);
    }
    case HeightMethod::logistic_b:
      return logistic_b(s, st);
    case HeightMethod::voxel:
    case HeightMethod::joint:
      return {};  // not a curve of one footprint's signals: set_external_readings
  }
  return {};
}

void set_external_readings(std::vector<FootprintEstimate>& estimates, HeightMethod method,
                           std::span<const RoofReading> roofs, const FootprintSignals& signals,
                           std::size_t min_signals) {
  if (roofs.size() != estimates.size())
    fail("the {} method read {} footprints, the estimates have {}", method_name(method),
         roofs.size(), estimates.size());
  std::vector<std::uint64_t> near(estimates.size(), 0);
  for (const Crossing& c : signals.crossings)
    near[c.footprint] += std::abs(c.height_m - roofs[c.footprint].roof_m) <= 8.0;
  for (std::size_t f = 0; f < estimates.size(); ++f)
    for (MethodEstimate& m : estimates[f].methods) {
      if (m.method != method) continue;
      m.signals = estimates[f].iinf;
      HeightReading& r = m.readings.at(0);
      if (!std::isfinite(roofs[f].roof_m) || m.signals < min_signals) continue;
      r.roof_m = roofs[f].roof_m;
      r.low_m = roofs[f].low_m;
      r.high_m = roofs[f].high_m;
      r.i8 = near[f];
    }
}

std::vector<FootprintEstimate> estimate_heights(const FootprintSignals& sig,
                                                const HeightSettings& st, bool keep_samples) {
  st.validate();
  const std::size_t footprints = sig.perimeter_length_m.size();
  const Pass pass = index_crossings(sig);
  // Order of each crossing along its path (0: the first footprint it enters).
  std::vector<std::uint32_t> order(sig.crossings.size());
  for (std::size_t c = 0; c < sig.crossings.size(); ++c)
    order[c] = static_cast<std::uint32_t>(c - sig.first[pass.path_of[c]]);

  const std::size_t methods = st.methods.size();
  // First pass (estimated occluders): every footprint from the paths that reach it first.
  std::vector<double> first_roof(footprints * methods, NAN);
  if (st.occluders == Occluders::estimated) {
    tbb::parallel_for(std::size_t{0}, footprints, [&](std::size_t f) {
      const HeightSamples s =
          samples_of(sig, pass, f, [&](std::uint32_t c) { return order[c] == 0; });
      if (s.size() < st.min_signals) return;
      for (std::size_t m = 0; m < methods; ++m)
        if (reads_footprint_signals(st.methods[m]))
          first_roof[f * methods + m] =
              readings_of(st.methods[m], estimate_curve(st.methods[m], s, st))[0];
    });
  }
  std::vector<FootprintEstimate> out(footprints);
  tbb::parallel_for(std::size_t{0}, footprints, [&](std::size_t f) {
    FootprintEstimate& e = out[f];
    e.iinf = pass.crossings_of[f].size();
    // Only the estimated-occluder rule depends on the method (through its first-pass roofs):
    // under the others every method reads the same samples, gathered once.
    const auto keep_for = [&](std::size_t m) {
      return [&, m](std::uint32_t c) {
        switch (st.occluders) {
          case Occluders::ignore:
            return true;
          case Occluders::first:
            return order[c] == 0;
          case Occluders::estimated:
            for (std::uint32_t j = sig.first[pass.path_of[c]]; j < c; ++j) {
              const double roof = first_roof[sig.crossings[j].footprint * methods + m];
              if (!(sig.crossings[j].height_m > roof + st.occluder_margin_m)) return false;
            }
            return true;
        }
        return true;
      };
    };
    HeightSamples shared, own;
    if (st.occluders != Occluders::estimated) shared = samples_of(sig, pass, f, keep_for(0));
    bool kept = false;
    for (std::size_t m = 0; m < methods; ++m) {
      MethodEstimate me;
      me.method = st.methods[m];
      for (const std::string& name : reading_names(me.method)) me.readings.push_back({name});
      if (!reads_footprint_signals(me.method)) {  // set_external_readings
        e.methods.push_back(std::move(me));
        continue;
      }
      if (st.occluders == Occluders::estimated) own = samples_of(sig, pass, f, keep_for(m));
      const HeightSamples& s = st.occluders == Occluders::estimated ? own : shared;
      me.signals = s.size();
      if (s.size() >= st.min_signals) {
        me.curve = estimate_curve(me.method, s, st);
        const std::vector<double> roofs = readings_of(me.method, me.curve);
        std::vector<double> lo(roofs.size(), INFINITY), hi(roofs.size(), -INFINITY);
        const bool any =
            std::any_of(roofs.begin(), roofs.end(), [](double r) { return std::isfinite(r); });
        for (int b = 0; any && b < st.bootstrap; ++b) {
          const HeightCurve replicate =
              estimate_curve(me.method, resample(s, st.seed, f, static_cast<std::uint64_t>(b)), st);
          const std::vector<double> h = readings_of(me.method, replicate);
          for (std::size_t k = 0; k < h.size(); ++k)
            if (std::isfinite(h[k])) lo[k] = std::min(lo[k], h[k]), hi[k] = std::max(hi[k], h[k]);
        }
        for (std::size_t k = 0; k < roofs.size(); ++k) {
          HeightReading& r = me.readings[k];
          if (!std::isfinite(roofs[k])) continue;
          r.roof_m = roofs[k];
          for (const double h : s.height_m) r.i8 += std::abs(h - r.roof_m) <= 8.0;
          if (lo[k] <= hi[k]) r.low_m = lo[k], r.high_m = hi[k];
        }
      }
      e.methods.push_back(std::move(me));
      if (keep_samples && !kept) {  // the first method that reads signals
        e.samples = s;
        kept = true;
      }
    }
  });
  return out;
}

}  // namespace umbra::mapping

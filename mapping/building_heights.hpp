#pragma once
// Building heights from the signals that cross each footprint (seed 000, Sections 2-3): the
// composite-image edge, the 4PL least-squares fit (with the paper's diffraction correction and
// as the plain inflection), LOWESS, the regression spline, and the 4PL-B classification
// baseline (Lines & Basiri 2021, fitted per footprint); each with its bootstrap min-max range.
//
// Clutter from nearer buildings: a path that enters another footprint first may have been
// blocked there, not here. `Occluders::first` (the default) keeps a crossing only when it is the
// first footprint its path enters; `estimated` first estimates every footprint that way, then
// also keeps a path for a footprint when it passes above the first-pass roof of every footprint
// it enters before (more signals, but a wrong first-pass roof lets clutter back in: on the Delft
// simulation it doubled the median error, docs/heights.md); `ignore` keeps every crossing (the
// paper's protocol).
#include <cstdint>
#include <string>
#include <vector>

#include "mapping/composite_image.hpp"
#include "mapping/footprint_signals.hpp"
#include "mapping/height_curve.hpp"
#include "mapping/height_samples.hpp"
#include "mapping/lowess.hpp"
#include "mapping/regression_spline.hpp"

namespace umbra::mapping {

enum class HeightMethod { edge, logistic, logistic_inflection, lowess, spline, logistic_b };

// "edge", "4pl", "4pl_inflection", "lowess", "spline", "4plb".
std::string method_name(HeightMethod m);
// "edge|4pl|lowess|spline|4plb|all", or a comma-separated list of them; 4pl brings
// 4pl_inflection with it. Throws naming the unknown one.
std::vector<HeightMethod> parse_methods(const std::string& text);

enum class Occluders { estimated, first, ignore };
Occluders parse_occluders(const std::string& text);

struct HeightSettings {
  std::vector<HeightMethod> methods{HeightMethod::edge};
  double step_m = 0.25;  // the height grid of the univariate curves
  LowessSettings lowess;
  SplineSettings spline;
  CompositeSettings composite;
  int bootstrap = 20;  // replicates for the min-max range; 0: none
  std::uint64_t seed = 1;
  std::size_t min_signals = 30;  // fewer: no height
  Occluders occluders = Occluders::first;
  double occluder_margin_m = 0.5;  // a path clears a nearer roof by at least this
  int logistic_b_iterations = 10;
  void validate() const;
};

struct MethodEstimate {
  HeightMethod method = HeightMethod::edge;
  double roof_m = NAN;               // in the receivers' height frame; NaN: too few signals
  double low_m = NAN, high_m = NAN;  // bootstrap min and max
  std::uint64_t signals = 0;         // the signals the method used
  std::uint64_t i8 = 0;              // of those, within 8 m of the estimate
  HeightCurve curve;
};

struct FootprintEstimate {
  std::uint64_t iinf = 0;  // every kept path that enters the footprint
  std::vector<MethodEstimate> methods;
  HeightSamples samples;  // the last method's signals (for plots), when asked to keep them
};

std::vector<FootprintEstimate> estimate_heights(const FootprintSignals& signals,
                                                const HeightSettings& settings,
                                                bool keep_samples = false);

// One method on one footprint's samples (no bootstrap): the curve and its height.
HeightCurve estimate_curve(HeightMethod method, const HeightSamples& samples,
                           const HeightSettings& settings);

}  // namespace umbra::mapping

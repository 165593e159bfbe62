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
#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "mapping/composite_image.hpp"
#include "mapping/footprint_signals.hpp"
#include "mapping/height_curve.hpp"
#include "mapping/height_samples.hpp"
#include "mapping/lowess.hpp"
#include "mapping/regression_spline.hpp"

namespace umbra::mapping {

// `voxel` (the Bayes-rule voxel baseline, voxel/footprint_roofs.hpp) and `joint` (every
// footprint's prism fitted to all the signals at once, mapping/joint_roofs.hpp) are estimated
// from all the observations, not from one footprint's signals: estimate_heights leaves their
// readings empty and set_external_readings fills them.
enum class HeightMethod { edge, logistic, lowess, spline, logistic_b, voxel, joint };

// False for voxel and joint.
bool reads_footprint_signals(HeightMethod m);

// "edge", "4pl", "lowess", "spline", "4plb", "voxel", "joint".
std::string method_name(HeightMethod m);
// The heights a method reads off one fit, named as the CSV's method column: the 4PL gives two
// ("4pl", the paper's c - 1.5/b, and "4pl_inflection", c), every other method one (its name).
std::vector<std::string> reading_names(HeightMethod m);
// "edge|4pl|lowess|spline|4plb|voxel|joint|all", or a comma-separated list of them
// ("4pl_inflection" is read as 4pl; "all" is the five signal-strength methods, without voxel and
// joint). Throws naming the unknown one.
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

struct HeightReading {
  std::string name;                  // reading_names()
  double roof_m = NAN;               // in the receivers' height frame; NaN: none found
  double low_m = NAN, high_m = NAN;  // bootstrap min and max
  std::uint64_t i8 = 0;              // signals within 8 m of roof_m
};

struct MethodEstimate {
  HeightMethod method = HeightMethod::edge;
  std::uint64_t signals = 0;  // the signals the method used (fewer than min_signals: no height)
  HeightCurve curve;
  std::vector<HeightReading> readings;  // one per reading_names(method), always
};

struct FootprintEstimate {
  std::uint64_t iinf = 0;  // every kept path that enters the footprint
  std::vector<MethodEstimate> methods;
  HeightSamples samples;  // the first signal-strength method's signals (for plots), if asked
};

// A roof found from all the observations, in the footprints' height frame (NaN: none).
struct RoofReading {
  double roof_m = NAN, low_m = NAN, high_m = NAN;
};

// The readings of `method` from `roofs` (one per footprint): `signals` = iinf, every path that
// enters the footprint, and i8 those within 8 m of the roof; fewer than `min_signals` paths: no
// height.
void set_external_readings(std::vector<FootprintEstimate>& estimates, HeightMethod method,
                           std::span<const RoofReading> roofs, const FootprintSignals& signals,
                           std::size_t min_signals);

std::vector<FootprintEstimate> estimate_heights(const FootprintSignals& signals,
                                                const HeightSettings& settings,
                                                bool keep_samples = false);

// One method on one footprint's samples (no bootstrap): the curve and its height (the 4PL's
// inflection in HeightCurve::inflection_m).
HeightCurve estimate_curve(HeightMethod method, const HeightSamples& samples,
                           const HeightSettings& settings);

}  // namespace umbra::mapping

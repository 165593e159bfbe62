#include "sampling/study_report.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/output_file.hpp"
#include "gnss/time.hpp"
#include "sampling/charts.hpp"
#include "sampling/metrics.hpp"

namespace umbra::sampling {
namespace {

// The paper's figures (seed 000, Table 3 and eq. 6).
constexpr double kPaperShareInf = 0.070, kPaperShare8 = 0.038, kPaperShare1 = 0.004;
constexpr double kPaperIntercept = 0.1288, kPaperSlope = -0.846;

double share(const StudyResult& r, std::size_t k) {
  return static_cast<double>(r.counts[k]) / static_cast<double>(r.observations);
}
// Indices into kIntersectionDistances (1, 2, 4, 8, 16, inf).
constexpr std::size_t metric_index(double d) {
  std::size_t k = 0;
  while (k + 1 < kIntersectionDistances.size() && kIntersectionDistances[k] != d) ++k;
  return k;
}
constexpr std::size_t kI1 = metric_index(1), kI8 = metric_index(8),
                      kIinf = metric_index(std::numeric_limits<double>::infinity());
static_assert(kIntersectionDistances[kI1] == 1 && kIntersectionDistances[kI8] == 8);

std::string metric_label(double d) { return std::isinf(d) ? "I_inf" : fmt::format("I_{:g}", d); }

std::map<char, int> satellites_per_system(const StudyContext& c) {
  std::map<char, int> n;
  for (const gnss::SatId& s : c.satellites) ++n[static_cast<char>(s.system)];
  return n;
}

}  // namespace

void write_study_outputs(const std::filesystem::path& dir, const StudySettings& s,
                         const StudyResult& r, const StudyContext& c) {
  const std::size_t bins = r.bin_observations.size();
  const auto centre = [&](std::size_t j) { return (j + 0.5) * s.distance_bin_m; };
  const auto probability = [&](std::size_t h, std::size_t j, std::size_t k) {
    return r.bin_observations[j] > 0 ? static_cast<double>(r.bin_contributing[h][j][k]) /
                                           static_cast<double>(r.bin_observations[j])
                                     : NAN;
  };
  write_text_file(dir / "probability_vs_distance.csv", [&](std::ostream& out) {
    out << "distance_m,building_height_m,metric,observations,contributing,probability\n";
    for (std::size_t h = 0; h < s.curve_heights_m.size(); ++h)
      for (std::size_t j = 0; j < bins; ++j)
        for (std::size_t k = 0; k < kCurveDistances.size(); ++k)
          out << fmt::format("{:g},{:g},{},{},{},{:.6f}\n", centre(j), s.curve_heights_m[h],
                             metric_label(kCurveDistances[k]), r.bin_observations[j],
                             r.bin_contributing[h][j][k], probability(h, j, k));
  });
  // Fig. 16: one panel per metric, one curve per building height (each panel its own scale:
  // I_1 is two orders below I_inf). The x axis stops at the area's half side less the
  // building's: farther bins reach only the square's corners.
  const std::array<std::array<std::uint8_t, 3>, 6> colours{
      {{68, 1, 84}, {49, 104, 142}, {53, 183, 121}, {230, 159, 0}, {204, 51, 17}, {0, 0, 0}}};
  std::vector<Panel> panels;
  for (std::size_t k = 0; k < kCurveDistances.size(); ++k) {
    Panel p;
    p.title = std::isinf(kCurveDistances[k])
                  ? std::string("I_inf: the path crosses the footprint (any height)")
                  : fmt::format("I_{0:g}: crosses within {0:g} m of the roof", kCurveDistances[k]);
    p.x_label = "distance from the building (m)";
    p.y_label = "probability of contributing";
    p.x_min = 0;
    p.x_max = s.area_side_m / 2 - s.building_side_m / 2;
    p.y_min = 0;
    p.y_max = 0;
    for (std::size_t h = 0; h < s.curve_heights_m.size(); ++h) {
      Series line;
      line.label = fmt::format("{:g} m building", s.curve_heights_m[h]);
      line.rgb = colours[h % colours.size()];
      for (std::size_t j = 0; j < bins && centre(j) <= p.x_max; ++j) {
        line.x.push_back(centre(j));
        line.y.push_back(probability(h, j, k));
        if (!std::isnan(line.y.back())) p.y_max = std::max(p.y_max, line.y.back());
      }
      p.series.push_back(std::move(line));
    }
    p.y_max = p.y_max > 0 ? p.y_max * 1.08 : 1.0;
    panels.push_back(std::move(p));
  }
  write_chart_png(dir / "probability_vs_distance.png",
                  fmt::format("Probability that an observation contributes to I_d vs distance "
                              "({} observations)",
                              r.observations),
                  panels, 2);

  write_text_file(dir / "elevation_histogram.csv", [&](std::ostream& out) {
    out << "elevation_deg_from,elevation_deg_to,observations,share\n";
    for (std::size_t e = 0; e < r.elevation_histogram.size(); ++e)
      out << fmt::format("{},{},{},{:.6f}\n", e, e + 1, r.elevation_histogram[e],
                         static_cast<double>(r.elevation_histogram[e]) / r.observations);
  });
  Panel hist;
  hist.title = fmt::format("cut-off {:g} deg, {} satellites", s.cutoff_deg, c.satellites.size());
  hist.x_label = "elevation (deg)";
  hist.y_label = "share of observations (%)";
  hist.x_min = 0;
  hist.x_max = 90;
  Series bars;
  bars.bars = true;
  bars.rgb = {49, 104, 142};
  for (std::size_t e = 0; e < r.elevation_histogram.size(); ++e) {
    bars.x.push_back(e + 0.5);
    bars.y.push_back(100.0 * static_cast<double>(r.elevation_histogram[e]) / r.observations);
    hist.y_max = std::max(hist.y_max, bars.y.back() * 1.1);
  }
  hist.series.push_back(std::move(bars));
  write_chart_png(dir / "elevation_histogram.png", "Distribution of observation elevations", {hist},
                  1);
  log::info("sampling study: figures and their data in {}", dir.string());
}

std::string study_json(const StudySettings& s, const StudyResult& r, const StudyContext& c) {
  nlohmann::ordered_json j;
  j["n"] = r.observer_epochs;
  j["observations"] = r.observations;
  j["nav"] = c.nav;
  j["day"] =
      fmt::format("{:04}-{:02}-{:02}", gnss::calendar_from_gps(s.start).year,
                  gnss::calendar_from_gps(s.start).month, gnss::calendar_from_gps(s.start).day);
  j["site"] = c.site;
  j["site_lat_deg"] = c.site_lat_deg;
  j["site_lon_deg"] = c.site_lon_deg;
  for (const auto& [system, count] : satellites_per_system(c))
    j["satellites"][std::string(1, system)] = count;
  j["building_side_m"] = s.building_side_m;
  j["building_height_m"] = s.building_height_m;
  j["area_side_m"] = s.area_side_m;
  j["antenna_height_m"] = s.antenna_height_m;
  j["cutoff_deg"] = s.cutoff_deg;
  j["seed"] = s.seed;
  j["share_I_inf"] = share(r, kIinf);
  j["share_I_8"] = share(r, kI8);
  j["share_I_1"] = share(r, kI1);
  for (std::size_t k = 0; k < kIntersectionDistances.size(); ++k)
    j["shares"][metric_label(kIntersectionDistances[k])] = share(r, k);
  j["logit_intercept"] = r.logit.intercept;
  j["logit_intercept_ci95"] = r.logit.intercept_ci;
  j["logit_slope"] = r.logit.slope;
  j["logit_slope_ci95"] = r.logit.slope_ci;
  j["paper"] = {{"share_I_inf", kPaperShareInf},
                {"share_I_8", kPaperShare8},
                {"share_I_1", kPaperShare1},
                {"logit_intercept", kPaperIntercept},
                {"logit_slope", kPaperSlope}};
  return j.dump(2);
}

std::string study_text(const StudySettings& s, const StudyResult& r, const StudyContext& c) {
  std::string systems;
  for (const auto& [system, count] : satellites_per_system(c))
    systems += fmt::format("{}{} {}", systems.empty() ? "" : ", ", system, count);
  std::string out = fmt::format(
      "sampling study (seed 000, Section 4.4)\n"
      "  building {:g} m x {:g} m, {:g} m high; observers in a {:g} m square, antenna {:g} m, "
      "cut-off {:g} deg\n"
      "  site {} (lat {:.4f}, lon {:.4f}); satellites: {}\n"
      "  {} observer-epochs, {} observations (signal paths)\n\n"
      "  metric   share      paper (Table 3)\n",
      s.building_side_m, s.building_side_m, s.building_height_m, s.area_side_m, s.antenna_height_m,
      s.cutoff_deg, c.site, c.site_lat_deg, c.site_lon_deg, systems, r.observer_epochs,
      r.observations);
  const std::map<std::size_t, double> paper{
      {kIinf, kPaperShareInf}, {kI8, kPaperShare8}, {kI1, kPaperShare1}};
  for (std::size_t k = kIntersectionDistances.size(); k-- > 0;) {
    const auto it = paper.find(k);
    out += fmt::format("  {:<7}  {:6.2f} %  {}\n", metric_label(kIntersectionDistances[k]),
                       100 * share(r, k),
                       it == paper.end() ? "" : fmt::format("{:.1f} %", 100 * it->second));
  }
  out += fmt::format(
      "\n  log-odds(contributes to I_inf) = {:.4f} ({:.4f} .. {:.4f}) {:+.4f} ({:.4f} .. {:.4f}) "
      "log(1 + distance)\n"
      "  paper (eq. 6):                    0.1288 (0.120 .. 0.138) -0.846 (-0.849 .. -0.843)\n",
      r.logit.intercept, r.logit.intercept_ci[0], r.logit.intercept_ci[1], r.logit.slope,
      r.logit.slope_ci[0], r.logit.slope_ci[1]);
  return out;
}

}  // namespace umbra::sampling

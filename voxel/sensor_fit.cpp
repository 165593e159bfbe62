#include "voxel/sensor_fit.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"
#include "gnss/smartloc.hpp"
#include "sampling/four_pl.hpp"

namespace umbra::voxel {
namespace {

double excess(const SensorModel& m, const LabelledSignal& s) {
  return s.cn0_dbhz - m.los_cn0_dbhz(s.el_deg);
}

}  // namespace

std::vector<LabelledSignal> read_smartloc_signals(const std::filesystem::path& path,
                                                  const gnss::OrbitSource& orbits,
                                                  std::uint64_t* left_out) {
  // The reader has every flag before it emits the first row.
  gnss::NlosFlags flags;
  gnss::ObservationOptions options;
  options.cutoff_deg = 90.0;  // the file lists what was received; missing rows carry no flag
  std::vector<LabelledSignal> out;
  std::uint64_t unflagged = 0;
  const auto stats = gnss::observations_from_smartloc(
      path, orbits, options,
      [&](const gnss::Observation& o) {
        if (!o.has_cn0()) return;
        const auto flag = flags.find({o.time, o.sat});
        if (flag == flags.end())
          ++unflagged;
        else
          out.push_back({o.el_deg, o.cn0_dbhz, true, !flag->second});
      },
      &flags);
  if (left_out != nullptr) *left_out = unflagged + stats.no_orbit;
  if (out.empty()) fail("{}: no signal with an NLOS flag (0 or 1) and an orbit", path.string());
  return out;
}

double ModelScore::accuracy() const {
  const double n =
      static_cast<double>(los_as_los + los_as_blocked + blocked_as_los + blocked_as_blocked);
  return n > 0 ? static_cast<double>(los_as_los + blocked_as_blocked) / n : NAN;
}

std::vector<LabelledSignal> read_labelled_signals(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  LineReader lines(in, path.string());
  std::string line;
  do {
    if (!lines.next(line))
      fail("{}: empty file (a labelled observation CSV is expected)", path.string());
  } while (line.rfind("#", 0) == 0);
  const std::vector<std::string> header = csv::split_line(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.size(); ++i) col[header[i]] = i;
  for (const char* name : {"el_deg", "cn0_dbhz"})
    if (!col.count(name)) fail("{}:{}: no '{}' column", path.string(), lines.line_number(), name);
  const bool has_state = col.count("state") > 0, has_los = col.count("los") > 0;
  if (!has_state && !has_los)
    fail(
        "{}:{}: no label: a 'state' column (los, diffracted, nlos, blocked: `umbra simulate`) or "
        "a 'los' column (1/0) is needed",
        path.string(), lines.line_number());
  const bool has_received = col.count("received") > 0;
  std::vector<LabelledSignal> out;
  while (lines.next(line)) {
    if (line.empty()) continue;
    const std::int64_t n = lines.line_number();
    const std::vector<std::string> f = csv::split_line(line);
    if (f.size() < header.size())
      fail("{}:{}: {} fields, the header has {}", path.string(), n, f.size(), header.size());
    LabelledSignal s;
    const auto el = csv::to_number(f[col.at("el_deg")]);
    if (!el || *el < -90 || *el > 90)
      fail("{}:{}: el_deg '{}' is not an elevation", path.string(), n, f[col.at("el_deg")]);
    s.el_deg = *el;
    const std::string& cn0 = f[col.at("cn0_dbhz")];
    s.received = has_received ? f[col.at("received")] == "1" : !cn0.empty();
    if (s.received) {
      const auto v = csv::to_number(cn0);
      if (!v) continue;  // received without C/N0: no evidence to fit
      s.cn0_dbhz = *v;
    } else {
      s.cn0_dbhz = NAN;
    }
    if (has_state) {
      const std::string& state = f[col.at("state")];
      if (state == "los")
        s.los = true;
      else if (state == "diffracted" || state == "nlos" || state == "blocked")
        s.los = false;
      else
        fail("{}:{}: state '{}' is not los, diffracted, nlos or blocked", path.string(), n, state);
    } else {
      const std::string& v = f[col.at("los")];
      if (v != "0" && v != "1") fail("{}:{}: los '{}' is not 0 or 1", path.string(), n, v);
      s.los = v == "1";
    }
    out.push_back(s);
  }
  if (out.empty()) fail("{}: no labelled rows", path.string());
  return out;
}

ModelScore score(const SensorModel& model, const std::vector<LabelledSignal>& signals) {
  ModelScore s;
  for (const LabelledSignal& x : signals) {
    const double l = x.received ? model.log_ratio(x.cn0_dbhz, x.el_deg) : model.missing_log_ratio();
    const bool said_los = l >= 0;
    if (x.los)
      ++(said_los ? s.los_as_los : s.los_as_blocked);
    else
      ++(said_los ? s.blocked_as_los : s.blocked_as_blocked);
  }
  return s;
}

SensorFit fit_sensor(const std::vector<LabelledSignal>& signals, const SensorModel& start) {
  SensorFit fit;
  fit.rows = signals.size();
  std::vector<double> x, y;
  double los_sum = 0, los_sq = 0, blk_sum = 0, blk_sq = 0;
  std::uint64_t los_n = 0, blk_n = 0, miss_los = 0, miss_blk = 0, all_los = 0, all_blk = 0;
  for (const LabelledSignal& s : signals) {
    (s.los ? all_los : all_blk) += 1;
    if (!s.received) {
      (s.los ? miss_los : miss_blk) += 1;
      continue;
    }
    const double e = excess(start, s);
    x.push_back(e);
    y.push_back(s.los ? 1.0 : 0.0);
    if (s.los) {
      los_sum += e;
      los_sq += e * e;
      ++los_n;
    } else {
      blk_sum += e;
      blk_sq += e * e;
      ++blk_n;
    }
  }
  fit.received = x.size();
  fit.los = all_los;
  if (los_n < 10 || blk_n < 10)
    fail("fit-sensor: {} received LOS and {} received non-LOS rows: at least 10 of each are needed",
         los_n, blk_n);

  // 4PL by least squares from the starting model's curve.
  const sampling::FourPl q =
      sampling::fit_four_pl(x, y, {},
                            {start.logistic_upper, start.logistic_lower,
                             start.logistic_slope_per_db, start.logistic_midpoint_db});
  const double p[4] = {q.upper, q.lower, q.slope, q.midpoint};
  fit.logistic = start;
  fit.logistic.kind = SensorKind::logistic;
  fit.logistic.logistic_upper = std::clamp(std::max(p[0], p[1]), 0.5001, 0.9999);
  fit.logistic.logistic_lower = std::clamp(std::min(p[0], p[1]), 0.0001, 0.4999);
  fit.logistic.logistic_slope_per_db = std::clamp(std::fabs(p[2]), 0.01, 20.0);
  fit.logistic.logistic_midpoint_db = std::clamp(p[3], -40.0, 40.0);
  const double miss_total = static_cast<double>(miss_los + miss_blk);
  if (miss_total > 0)
    fit.logistic.missing_p_los = std::clamp((miss_los + 0.5) / (miss_total + 1.0), 0.001, 0.999);

  // Mixture: class moments and missing shares.
  fit.mixture = start;
  fit.mixture.kind = SensorKind::mixture;
  const double los_mean = los_sum / los_n;
  const double los_sd = std::sqrt(std::max(1e-6, los_sq / los_n - los_mean * los_mean));
  const double blk_mean = blk_sum / blk_n;
  const double blk_sd = std::sqrt(std::max(1e-6, blk_sq / blk_n - blk_mean * blk_mean));
  // A Rician amplitude with factor K spreads about 20 / ln 10 / sqrt(2K) dB around its mean.
  const double k = std::pow(20.0 / std::log(10.0) / los_sd, 2) / 2.0;
  fit.mixture.rician_k_db = std::clamp(10.0 * std::log10(k), -10.0, 30.0);
  fit.mixture.blocked_loss_db = std::clamp(los_mean - blk_mean, 0.0, 40.0);
  fit.mixture.blocked_sigma_db = std::clamp(blk_sd, 0.11, 20.0);
  if (miss_total > 0) {  // a table without missing rows says nothing about them: keep the start's
    fit.mixture.missing_given_los = std::clamp((miss_los + 0.5) / (all_los + 1.0), 0.001, 0.999);
    fit.mixture.missing_given_blocked =
        std::clamp((miss_blk + 0.5) / (all_blk + 1.0), 0.001, 0.999);
  }
  fit.logistic.validate("fit-sensor (fitted logistic model)");
  fit.mixture.validate("fit-sensor (fitted mixture model)");
  fit.logistic_score = score(fit.logistic, signals);
  fit.mixture_score = score(fit.mixture, signals);

  std::map<int, std::pair<std::uint64_t, std::uint64_t>> bins;  // 2 dB bin -> (count, los)
  for (std::size_t i = 0; i < x.size(); ++i) {
    auto& b = bins[static_cast<int>(std::floor(x[i] / 2.0))];
    ++b.first;
    b.second += y[i] > 0.5;
  }
  for (const auto& [bin, counts] : bins) {
    if (counts.first < 20) continue;
    const double centre = 2.0 * bin + 1.0;
    const SensorModel& m = fit.logistic;
    const double fitted =
        m.logistic_lower +
        (m.logistic_upper - m.logistic_lower) /
            (1.0 + std::exp(-m.logistic_slope_per_db * (centre - m.logistic_midpoint_db)));
    fit.bins.push_back(
        {centre, counts.first, static_cast<double>(counts.second) / counts.first, fitted});
  }
  return fit;
}

}  // namespace umbra::voxel

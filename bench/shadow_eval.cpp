// Scores an `umbra shadowmatch` track against the simulator's truth (docs/shadowmatch.md): per
// epoch the horizontal error of the reported fix and of the estimate, split along / across the
// direction of travel (the true positions of the neighbouring epochs; a walk's legs follow the
// streets, so "across" is cross-street). Static receivers get the horizontal error only. With
// --dtm, the street's centre line across the direction of travel (half-way between the first
// building cells, DSM - DTM > 2 m, within 40 m either side) gives the share of epochs whose
// fix / estimate lies on the truth's side of the street (epochs within 1 m of the centre left out).
//   shadow_eval DSM SIM.csv TRACK.csv [--dtm DTM] [--label TEXT]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/csv.hpp"
#include "core/error.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/time.hpp"

namespace {

using Key = std::pair<std::string, long long>;  // receiver, milliseconds of GPS time

std::map<std::string, std::size_t> header_of(std::ifstream& in, const std::string& path) {
  std::string line;
  if (!std::getline(in, line)) umbra::fail("{}: empty", path);
  const auto f = umbra::csv::split_line(line);
  std::map<std::string, std::size_t> col;
  for (std::size_t k = 0; k < f.size(); ++k) col[f[k]] = k;
  return col;
}

long long millis(const std::string& week, const std::string& tow) {
  return std::llround(umbra::gnss::gps_from_week_tow(std::stoi(week), std::stod(tow)) * 1000);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

std::vector<double> magnitudes(std::vector<double> v) {
  for (double& e : v) e = std::abs(e);
  return v;
}

double share_at_most(const std::vector<double>& v, double limit) {
  if (v.empty()) return NAN;
  return static_cast<double>(
             std::count_if(v.begin(), v.end(), [&](double e) { return std::abs(e) <= limit; })) /
         static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Shadow matching track against the simulator's truth"};
  std::string dsm_path, sim_path, track_path, dtm_path, label = "run";
  app.add_option("dsm", dsm_path)->required();
  app.add_option("sim", sim_path)->required();
  app.add_option("track", track_path)->required();
  app.add_option("--label", label);
  app.add_option("--dtm", dtm_path);
  CLI11_PARSE(app, argc, argv);
  try {
    const auto dsm = umbra::raster::RasterSource::open(dsm_path, umbra::raster::GridCheck::any);
    const umbra::gnss::EcefToDsm to_dsm(dsm);
    const auto dsm_heights = dsm.read_all();
    std::optional<umbra::raster::Raster<float>> dtm;
    if (!dtm_path.empty())
      dtm = umbra::raster::RasterSource::open(dtm_path, umbra::raster::GridCheck::any).read_all();
    // Distance along (nx, ny) to the first building cell, or NaN within 40 m.
    const auto wall = [&](double x, double y, double nx, double ny) -> double {
      for (double d = 0.25; d <= 40; d += 0.25) {
        const double px = x + d * nx, py = y + d * ny;
        const auto c = dsm_heights.georef.transform.cell_at(px, py);
        const auto g = dtm->georef.transform.cell_at(px, py);
        if (c.row < 0 || c.col < 0 || c.row >= dsm_heights.height() ||
            c.col >= dsm_heights.width() || g.row < 0 || g.col < 0 || g.row >= dtm->height() ||
            g.col >= dtm->width())
          return static_cast<double>(NAN);
        const float top =
            dsm_heights.data[static_cast<std::size_t>(c.row * dsm_heights.width() + c.col)];
        const float ground = dtm->data[static_cast<std::size_t>(g.row * dtm->width() + g.col)];
        if (std::isfinite(top) && std::isfinite(ground) && top - ground > 2) return d;
      }
      return static_cast<double>(NAN);
    };
    std::size_t sided = 0, right_side = 0, fix_right_side = 0;
    std::map<Key, std::array<double, 2>> truth;
    {
      std::ifstream in(sim_path);
      const auto col = header_of(in, sim_path);
      for (const char* c : {"true_x", "true_y", "true_z", "receiver", "gps_week", "tow_s"})
        if (!col.count(c))
          umbra::fail("{}: no {} column (a simulator table is needed)", sim_path, c);
      std::string line;
      while (std::getline(in, line)) {
        const auto f = umbra::csv::split_line(line);
        const Key key{f[col.at("receiver")], millis(f[col.at("gps_week")], f[col.at("tow_s")])};
        if (truth.count(key)) continue;
        const auto xy =
            to_dsm(umbra::gnss::Vec3(std::stod(f[col.at("true_x")]), std::stod(f[col.at("true_y")]),
                                     std::stod(f[col.at("true_z")])));
        truth[key] = {xy[0], xy[1]};
      }
    }
    std::vector<double> fix_h, est_h, fix_cross, est_cross, est_along;
    std::ifstream in(track_path);
    const auto col = header_of(in, track_path);
    std::string line;
    while (std::getline(in, line)) {
      const auto f = umbra::csv::split_line(line);
      const Key key{f[col.at("receiver")], millis(f[col.at("gps_week")], f[col.at("tow_s")])};
      const auto it = truth.find(key);
      if (it == truth.end())
        umbra::fail("{}: epoch {} of {} is not in {}", track_path, key.second, key.first, sim_path);
      const double tx = it->second[0], ty = it->second[1];
      const double fx = std::stod(f[col.at("fix_x")]) - tx, fy = std::stod(f[col.at("fix_y")]) - ty;
      const double ex = std::stod(f[col.at("x")]) - tx, ey = std::stod(f[col.at("y")]) - ty;
      fix_h.push_back(std::hypot(fx, fy));
      est_h.push_back(std::hypot(ex, ey));
      // Direction of travel: the true positions one epoch before and after.
      const auto next = std::next(it);
      const auto prev = it == truth.begin() ? truth.end() : std::prev(it);
      double dx = 0, dy = 0;
      if (next != truth.end() && next->first.first == key.first)
        dx += next->second[0] - tx, dy += next->second[1] - ty;
      if (prev != truth.end() && prev->first.first == key.first)
        dx += tx - prev->second[0], dy += ty - prev->second[1];
      const double n = std::hypot(dx, dy);
      if (n < 0.05) continue;  // standing (a pause or a static receiver)
      dx /= n, dy /= n;
      fix_cross.push_back(fx * dy - fy * dx);
      est_cross.push_back(ex * dy - ey * dx);
      if (dtm) {
        // n = (dy, -dx); walls at +plus and -minus along it; the centre line at (plus - minus) / 2.
        const double plus = wall(tx, ty, dy, -dx), minus = wall(tx, ty, -dy, dx);
        const double centre = (plus - minus) / 2;
        if (std::isfinite(centre) && std::abs(centre) >= 1) {
          ++sided;
          right_side += (est_cross.back() - centre > 0) == (0 - centre > 0);
          fix_right_side += (fix_cross.back() - centre > 0) == (0 - centre > 0);
        }
      }
      est_along.push_back(ex * dx + ey * dy);
    }
    const double n = static_cast<double>(sided);
    const std::string side = sided ? fmt::format(" {:.0f} % / {:.0f} % ({}) |",
                                                 100.0 * static_cast<double>(fix_right_side) / n,
                                                 100.0 * static_cast<double>(right_side) / n, sided)
                                   : std::string(dtm ? " - |" : "");
    fmt::print(
        "| {} | {} | {:.2f} / {:.2f} | {:.2f} / {:.2f} | {:.2f} | {:.2f} | {:.0f} % | {:.0f} % | "
        "{:.2f} |{}\n",
        label, est_h.size(), quantile(fix_h, 0.5), quantile(fix_h, 0.8), quantile(est_h, 0.5),
        quantile(est_h, 0.8), quantile(fix_cross, 0.5), quantile(magnitudes(est_cross), 0.5),
        100 * share_at_most(fix_cross, 3.0), 100 * share_at_most(est_cross, 3.0),
        quantile(magnitudes(est_along), 0.5), side);
  } catch (const std::exception& e) {
    fmt::print(stderr, "shadow_eval: {}\n", e.what());
    return 1;
  }
  return 0;
}

// Compares umbra's point-mode masks with GRASS r.horizon's, and both with a fine-sampled
// reference of our own, to show where and why they differ.
//
// The reference treats the DSM as what a raster literally is, flat-topped cells (prisms), and
// walks the ray from the target cell's centre in steps of 1/20 cell, taking the height of the
// cell each sample falls in (the target cell excluded) at the sample's true distance. It is the
// horizon of the prism model without any per-row/column checkpoint discretisation: umbra's
// checkpoints (one per row or column, eq. 2) and r.horizon's samples (one per cell size along
// the ray) are both approximations of it, and they differ most where the masking obstacle is
// within a few cells.
//
// r.horizon files hold "azimuth,horizon_height" with the azimuth counter-clockwise from east
// (GRASS convention) and heights in degrees (-d); they are converted to compass azimuths here,
// at the boundary, never inside umbra.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "raster/gdal_io.hpp"

namespace {
using namespace umbra;

double prism_reference_deg(const raster::Raster<float>& dsm, CellIndex t, double azimuth_deg,
                           double max_distance_m) {
  const double sx = dsm.georef.transform.cell_width_m, sy = dsm.georef.transform.cell_height_m;
  const double e = std::sin(deg_to_rad(azimuth_deg)), n = std::cos(deg_to_rad(azimuth_deg));
  const double h0 = dsm.at(t.row, t.col);
  const double step_m = std::min(sx, sy) / 20.0;
  double best = -INFINITY;
  for (double d = step_m; d <= max_distance_m; d += step_m) {
    const double col = t.col + 0.5 + d * e / sx, row = t.row + 0.5 - d * n / sy;
    const auto r = static_cast<std::int64_t>(std::floor(row));
    const auto c = static_cast<std::int64_t>(std::floor(col));
    if (r < 0 || c < 0 || r >= dsm.height() || c >= dsm.width()) break;
    if (r == t.row && c == t.col) continue;
    const float h = dsm.at(r, c);
    if (!std::isnan(h)) best = std::max(best, (h - h0) / d);
  }
  return rad_to_deg(std::atan(best));
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

std::map<double, double> read_rhorizon(const std::string& path) {
  std::ifstream in(path);
  if (!in) fail("{}: missing r.horizon output", path);
  std::map<double, double> compass;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    double az = 0, el = 0;
    char comma = 0;
    if (!(s >> az >> comma >> el) || comma != ',') continue;  // header
    double c = std::fmod(90.0 - az + 720.0, 360.0);
    if (std::fabs(c - 360.0) < 1e-6) c = 0.0;
    compass[std::round(c * 1e6) / 1e6] = el;
  }
  return compass;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"umbra vs r.horizon vs a fine-sampled prism reference"};
  std::string dsm_path, umbra_json, rhorizon_dir, out_csv;
  app.add_option("--dsm", dsm_path)->required();
  app.add_option("--umbra", umbra_json, "umbra sem --json output")->required();
  app.add_option("--rhorizon", rhorizon_dir, "folder of <point id>.csv from r.horizon -d")->required();
  app.add_option("--out", out_csv, "per point and azimuth differences")->required();
  CLI11_PARSE(app, argc, argv);
  try {
    const auto source = raster::RasterSource::open(dsm_path, raster::GridCheck::metric_north_up);
    const auto dsm = source.read_all();
    std::ifstream in(umbra_json);
    const auto doc = nlohmann::json::parse(in);
    const double max_distance =
        doc["max_distance_m"].is_null() ? 1e12 : doc["max_distance_m"].get<double>();
    const double cell = source.georef().transform.cell_width_m;
    std::ofstream out(out_csv);
    out << "point,azimuth_deg,umbra_deg,rhorizon_deg,reference_deg,umbra_horizon_distance_m,"
           "abs_diff_deg\n";
    std::vector<double> all, umbra_ref, grass_ref;
    struct Bin { const char* name; double lo, hi; std::vector<double> diffs, umbra_ref, grass_ref; };
    std::vector<Bin> bins = {{"< 2 cells", 0, 2, {}, {}, {}}, {"2-5 cells", 2, 5, {}, {}, {}},
                             {"5-20 cells", 5, 20, {}, {}, {}}, {">= 20 cells", 20, 1e12, {}, {}, {}}};
    for (const auto& p : doc["points"]) {
      const std::string id = p["point"];
      const auto grass = read_rhorizon(rhorizon_dir + "/" + id + ".csv");
      const CellIndex cell_index{p["row"].get<std::int64_t>(), p["col"].get<std::int64_t>()};
      for (std::size_t a = 0; a < p["azimuth_deg"].size(); ++a) {
        const double az = p["azimuth_deg"][a];
        const auto it = grass.find(std::round(az * 1e6) / 1e6);
        if (it == grass.end()) fail("r.horizon output for {} lacks azimuth {}", id, az);
        const double u = p["elevation_deg"][a], g = it->second;
        const double ref = prism_reference_deg(dsm, cell_index, az, max_distance);
        const double dist = p["horizon_distance_m"][a].is_null() ? 1e12 : p["horizon_distance_m"][a].get<double>();
        const double diff = std::fabs(u - g);
        out << fmt::format("{},{:g},{:.4f},{:.4f},{:.4f},{:.3f},{:.4f}\n", id, az, u, g, ref, dist, diff);
        all.push_back(diff);
        umbra_ref.push_back(std::fabs(u - ref));
        grass_ref.push_back(std::fabs(g - ref));
        for (auto& b : bins)
          if (dist / cell >= b.lo && dist / cell < b.hi) {
            b.diffs.push_back(diff);
            b.umbra_ref.push_back(std::fabs(u - ref));
            b.grass_ref.push_back(std::fabs(g - ref));
          }
      }
    }
    fmt::print("points: {}, point-azimuths: {}\n", doc["points"].size(), all.size());
    fmt::print("|umbra - r.horizon|: median {:.3f} deg, p90 {:.3f} deg, p99 {:.3f} deg, max {:.2f} deg\n",
               quantile(all, 0.5), quantile(all, 0.9), quantile(all, 0.99), quantile(all, 1.0));
    fmt::print("against the fine-sampled prism reference: umbra median {:.3f} / p90 {:.3f} deg, "
               "r.horizon median {:.3f} / p90 {:.3f} deg\n",
               quantile(umbra_ref, 0.5), quantile(umbra_ref, 0.9), quantile(grass_ref, 0.5),
               quantile(grass_ref, 0.9));
    fmt::print("by distance of the masking checkpoint (umbra):\n");
    fmt::print("  {:<12} {:>6} {:>8} {:>8} {:>9} {:>10} {:>10}\n", "distance", "share", "median",
               "p90", "> 1.5 deg", "umbra-ref", "grass-ref");
    for (const auto& b : bins) {
      const auto over = std::count_if(b.diffs.begin(), b.diffs.end(), [](double d) { return d > 1.5; });
      fmt::print("  {:<12} {:>5.1f}% {:>8.3f} {:>8.3f} {:>8.1f}% {:>10.3f} {:>10.3f}\n", b.name,
                 100.0 * static_cast<double>(b.diffs.size()) / static_cast<double>(all.size()),
                 quantile(b.diffs, 0.5), quantile(b.diffs, 0.9),
                 b.diffs.empty() ? 0.0 : 100.0 * static_cast<double>(over) / static_cast<double>(b.diffs.size()),
                 quantile(b.umbra_ref, 0.5), quantile(b.grass_ref, 0.5));
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

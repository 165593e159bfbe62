// Compares umbra's point-mode masks with GRASS r.horizon's, and both with a brute-force
// reference of our own, to show where and why they differ.
//
// The reference takes every cell the azimuth's ray crosses (its supercover, found by walking
// the line from the target's centre in steps of 1/50 cell), each at its cell-centre distance,
// and keeps max atan(dh / D). umbra's checkpoints (one per row or column, eq. 2) are a subset
// of these cells, and so are r.horizon's samples (one per cell size along the ray, from the
// cell it starts in): each method's mask is <= the reference, and each misses the cells the
// other one samples. The misses matter most where the masking obstacle is a few cells away:
// a wall one cell off the line is steep, and one method sees it while the other does not.
//
// r.horizon files hold "azimuth,horizon_height" with the azimuth counter-clockwise from east
// (GRASS convention) and heights in degrees (-d); they are converted to compass azimuths here,
// at the boundary, never inside umbra.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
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

struct Reference {
  double elevation_deg;
  double distance_m;  // of the cell that sets it
};

Reference supercover_reference(const raster::Raster<float>& dsm, CellIndex t, double azimuth_deg,
                               double max_distance_m) {
  const double sx = dsm.georef.transform.cell_width_m, sy = dsm.georef.transform.cell_height_m;
  const double e = std::sin(deg_to_rad(azimuth_deg)), n = std::cos(deg_to_rad(azimuth_deg));
  const double h0 = dsm.at(t.row, t.col);
  const double step_m = std::min(sx, sy) / 50.0;
  double best = -INFINITY, best_d = NAN;
  std::int64_t last_r = t.row, last_c = t.col;
  for (double d = step_m;; d += step_m) {
    const auto r = static_cast<std::int64_t>(std::floor(t.row + 0.5 - d * n / sy));
    const auto c = static_cast<std::int64_t>(std::floor(t.col + 0.5 + d * e / sx));
    if (r < 0 || c < 0 || r >= dsm.height() || c >= dsm.width()) break;
    if (r == last_r && c == last_c) continue;
    last_r = r;
    last_c = c;
    const double centre = std::hypot((c - t.col) * sx, (r - t.row) * sy);
    if (centre > max_distance_m) break;
    const float h = dsm.at(r, c);
    if (!std::isnan(h) && (h - h0) / centre > best) {
      best = (h - h0) / centre;
      best_d = centre;
    }
  }
  return {rad_to_deg(std::atan(best)), best_d};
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
  app.add_option("--rhorizon", rhorizon_dir, "folder of <point id>.csv from r.horizon -d")
      ->required();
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
    out << "point,azimuth_deg,umbra_deg,rhorizon_deg,reference_deg,reference_distance_m,"
           "abs_diff_deg\n";
    std::vector<double> all, umbra_ref, grass_ref;
    struct Row {
      double diff;
      std::string id;
      double az, u, g, ref, dist;
    };
    std::vector<Row> diff_rows;
    struct Bin {
      const char* name;
      double lo, hi;
      std::vector<double> diffs, umbra_ref, grass_ref;
    };
    std::vector<Bin> bins = {{"< 2 cells", 0, 2, {}, {}, {}},
                             {"2-5 cells", 2, 5, {}, {}, {}},
                             {"5-20 cells", 5, 20, {}, {}, {}},
                             {">= 20 cells", 20, 1e12, {}, {}, {}}};
    for (const auto& p : doc["points"]) {
      const std::string id = p["point"];
      const auto grass = read_rhorizon(rhorizon_dir + "/" + id + ".csv");
      const CellIndex cell_index{p["row"].get<std::int64_t>(), p["col"].get<std::int64_t>()};
      for (std::size_t a = 0; a < p["azimuth_deg"].size(); ++a) {
        const double az = p["azimuth_deg"][a];
        const auto it = grass.find(std::round(az * 1e6) / 1e6);
        if (it == grass.end()) fail("r.horizon output for {} lacks azimuth {}", id, az);
        const double u = p["elevation_deg"][a], g = it->second;
        const Reference reference = supercover_reference(dsm, cell_index, az, max_distance);
        const double ref = reference.elevation_deg;
        const double dist = std::isnan(reference.distance_m) ? 1e12 : reference.distance_m;
        if (diff_rows.size() < 1000000)
          diff_rows.push_back({std::fabs(u - g), id, az, u, g, ref, dist});
        const double diff = std::fabs(u - g);
        out << fmt::format("{},{:g},{:.4f},{:.4f},{:.4f},{:.3f},{:.4f}\n", id, az, u, g, ref, dist,
                           diff);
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
    fmt::print(
        "|umbra - r.horizon|: median {:.3f} deg, p90 {:.3f} deg, p99 {:.3f} deg, max {:.2f} deg\n",
        quantile(all, 0.5), quantile(all, 0.9), quantile(all, 0.99), quantile(all, 1.0));
    fmt::print(
        "below the supercover reference: umbra median {:.3f} / p90 {:.3f} deg, "
        "r.horizon median {:.3f} / p90 {:.3f} deg\n",
        quantile(umbra_ref, 0.5), quantile(umbra_ref, 0.9), quantile(grass_ref, 0.5),
        quantile(grass_ref, 0.9));
    fmt::print("by distance of the cell that sets the reference mask:\n");
    fmt::print("  {:<12} {:>6} {:>8} {:>8} {:>9} {:>10} {:>10}\n", "distance", "share", "median",
               "p90", "> 1.5 deg", "umbra-ref", "grass-ref");
    for (const auto& b : bins) {
      const auto over =
          std::count_if(b.diffs.begin(), b.diffs.end(), [](double d) { return d > 1.5; });
      fmt::print("  {:<12} {:>5.1f}% {:>8.3f} {:>8.3f} {:>8.1f}% {:>10.3f} {:>10.3f}\n", b.name,
                 100.0 * static_cast<double>(b.diffs.size()) / static_cast<double>(all.size()),
                 quantile(b.diffs, 0.5), quantile(b.diffs, 0.9),
                 b.diffs.empty()
                     ? 0.0
                     : 100.0 * static_cast<double>(over) / static_cast<double>(b.diffs.size()),
                 quantile(b.umbra_ref, 0.5), quantile(b.grass_ref, 0.5));
    }
    std::sort(diff_rows.begin(), diff_rows.end(),
              [](const Row& a, const Row& b) { return a.diff > b.diff; });
    fmt::print(
        "largest differences (point, azimuth: umbra / r.horizon / reference, reference "
        "distance):\n");
    for (std::size_t i = 0; i < std::min<std::size_t>(8, diff_rows.size()); ++i) {
      const Row& r = diff_rows[i];
      fmt::print("  {} {:>5g} deg: {:7.2f} / {:7.2f} / {:7.2f} deg at {:.2f} m\n", r.id, r.az, r.u,
                 r.g, r.ref, r.dist);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

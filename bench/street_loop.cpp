// A walking loop through the streets of a DSM for the voxel evaluation (docs/voxel.md): from a
// street cell of --box (of cell K of an N-cell grid over it with --region K/N), SEGMENTS legs
// of 10-60 m, each kept only when every point along it (every half metre) is street level (the
// DSM within --tolerance of the terrain model) and inside the box; then the same legs back, so
// the walk closes on itself. Writes the waypoints as CSV id,x,y for `umbra simulate --walk`.
//   street_loop DSM DTM --box XMIN,YMIN,XMAX,YMAX [--region K/N] [--segments 60] [--seed 1]
//               -o loop.csv
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "core/counter_rng.hpp"
#include "core/error.hpp"
#include "raster/gdal_io.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  CLI::App app{"A walking loop through a DSM's streets"};
  std::string dsm_path, dtm_path, box_text, output;
  int segments = 60;
  std::uint64_t seed = 1;
  double tolerance = 0.5;
  app.add_option("dsm", dsm_path)->required();
  app.add_option("dtm", dtm_path)->required();
  app.add_option("--box", box_text, "XMIN,YMIN,XMAX,YMAX")->required();
  app.add_option("--segments", segments)->check(CLI::Range(1, 10000));
  app.add_option("--seed", seed);
  app.add_option("--tolerance", tolerance);
  std::string region_text;
  app.add_option("--region", region_text,
                 "K/N: start in cell K (0-based) of N of a grid over --box");
  app.add_option("-o", output)->required();
  CLI11_PARSE(app, argc, argv);
  try {
    int region = 0, region_count = 0;
    if (!region_text.empty() &&
        (std::sscanf(region_text.c_str(), "%d/%d", &region, &region_count) != 2 ||
         region_count < 1 || region < 0 || region >= region_count))
      fail("--region '{}': K/N with 0 <= K < N", region_text);
    double box[4];
    if (std::sscanf(box_text.c_str(), "%lf,%lf,%lf,%lf", &box[0], &box[1], &box[2], &box[3]) != 4)
      fail("--box '{}': XMIN,YMIN,XMAX,YMAX", box_text);
    const auto dsm = raster::RasterSource::open(dsm_path, raster::GridCheck::metric_north_up);
    const auto dtm = raster::RasterSource::open(dtm_path, raster::GridCheck::metric_north_up);
    const raster::Georef& g = dsm.georef();
    const auto surface = dsm.read_all(), terrain = dtm.read_all();
    const raster::GeoTransform& t = g.transform;
    const auto street = [&](double x, double y) {
      if (x < box[0] || x > box[2] || y < box[1] || y > box[3]) return false;
      const auto c = static_cast<std::int64_t>(std::floor((x - t.origin_x) / t.cell_width_m));
      const auto r = static_cast<std::int64_t>(std::floor((t.origin_y - y) / t.cell_height_m));
      if (c < 0 || r < 0 || c >= g.width || r >= g.height) return false;
      const float s = surface.at(r, c), e = terrain.at(r, c);
      return std::isfinite(s) && std::isfinite(e) && std::fabs(s - e) <= tolerance;
    };
    const CounterRng rng(seed);
    std::uint64_t draw = 0;
    // Walks from up to 200 street cells of the box (the first near its centre, then random
    // ones); the walk with the most legs is kept.
    // A walker keeps roughly its heading (within 35 degrees, three legs in four) and does not
    // turn back (not within 60 degrees of the reverse), so a walk covers streets, not a corner.
    const auto walk = [&](double x, double y) {
      std::vector<std::pair<double, double>> legs{{x, y}};
      double heading = rng.uniform(5, draw) * 2 * std::numbers::pi;
      for (int s = 0; s < segments; ++s)
        for (int attempt = 0; attempt < 200; ++attempt, ++draw) {
          const bool keep = attempt < 150 && rng.uniform(6, draw) < 0.75;
          const double a =
              keep ? heading + (rng.uniform(1, draw) - 0.5) * (70.0 / 180.0) * std::numbers::pi
                   : rng.uniform(1, draw) * 2 * std::numbers::pi;
          const double turn = std::remainder(a - heading, 2 * std::numbers::pi);
          if (s > 0 && std::fabs(turn) > (120.0 / 180.0) * std::numbers::pi) continue;
          const double len = 10 + 50 * rng.uniform(2, draw);
          // Every half metre and the leg's end itself.
          bool ok = street(x + len * std::sin(a), y + len * std::cos(a));
          for (double d = 0.5; d < len && ok; d += 0.5)
            ok = street(x + d * std::sin(a), y + d * std::cos(a));
          if (!ok) continue;
          x += len * std::sin(a);
          y += len * std::cos(a);
          heading = a;
          legs.emplace_back(x, y);
          break;
        }
      return legs;
    };
    // The start: in cell K of N of a grid over the box (--region K/N), or anywhere in it.
    double rx0 = box[0], ry0 = box[1], rw = box[2] - box[0], rh = box[3] - box[1];
    if (region_count > 0) {
      const int cols = static_cast<int>(std::ceil(std::sqrt(static_cast<double>(region_count))));
      const int rows = (region_count + cols - 1) / cols;
      rw /= cols;
      rh /= rows;
      rx0 += rw * (region % cols);
      ry0 += rh * (region / cols);
    }
    std::vector<std::pair<double, double>> legs;
    for (int start = 0; start < 400 && static_cast<int>(legs.size()) <= segments / 2; ++start) {
      const double x = rx0 + rw * rng.uniform(3, draw), y = ry0 + rh * rng.uniform(4, draw);
      ++draw;
      if (!street(x, y)) continue;
      auto candidate = walk(x, y);
      if (candidate.size() > legs.size()) legs = std::move(candidate);
    }
    if (legs.size() < 2) fail("{}: no street leg of 10 m inside --box", dsm_path);
    std::FILE* out = std::fopen(output.c_str(), "w");
    if (out == nullptr) fail("{}: cannot write", output);
    std::fprintf(out, "id,x,y\n");
    int n = 0;
    double walked = 0;
    for (std::size_t i = 0; i < legs.size(); ++i, ++n)
      std::fprintf(out, "w%d,%.3f,%.3f\n", n, legs[i].first, legs[i].second);
    // And back (the walker returns from the last waypoint to the first by itself).
    for (std::size_t i = legs.size() - 1; i-- > 1; ++n)
      std::fprintf(out, "w%d,%.3f,%.3f\n", n, legs[i].first, legs[i].second);
    for (std::size_t i = 1; i < legs.size(); ++i)
      walked += std::hypot(legs[i].first - legs[i - 1].first, legs[i].second - legs[i - 1].second);
    std::fclose(out);
    fmt::print(stderr, "{} waypoints, {:.0f} m out and as much back, written to {}\n", n, walked,
               output);
  } catch (const Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

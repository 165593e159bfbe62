// The road-side cuboid evaluation of docs/roadside.md (scripts/roadside_eval.sh):
//   roadside_eval street DSM DTM --box XMIN,YMIN,XMAX,YMAX [--length 150] [--min-width 10]
//     -o waypoints.csv
//     finds the straight street of the box with buildings on both sides most of its length
//     (every point of it street level: DSM within 0.5 m of the DTM), and prints its centre line
//     half-way between the facades as X0,Y0,X1,Y1 and W0 (the median facade-to-facade width);
//     the waypoints are the drive for `umbra simulate --walk`.
//   roadside_eval score DSM DTM PROFILE.csv --road X0,Y0,X1,Y1 --road-width W0 --depth W1
//     --label TEXT: per profile cell the truth is the 90th percentile of DSM - DTM over the cell's
//     strip (W0/2 to W0/2 + W1 off the centre line); prints one markdown row.
//   roadside_eval synthetic --origin X,Y [--azimuth A] -o footprints.geojson --waypoints wp.csv:
//     the synthetic street of known cuboids (see synthetic() below); prints its centre line.
//   roadside_eval flip SIM.csv --fraction F --seed S -o OUT.csv: misclassifies a fraction of the
//     rows (state los / diffracted -> nlos, nlos / blocked -> los), each row drawn independently.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>

#include "core/counter_rng.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "mapping/road_geometry.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/gdal_io.hpp"

namespace {

using namespace umbra;

std::vector<double> numbers(const std::string& text, std::size_t n, const char* flag) {
  std::vector<double> v;
  for (const auto& f : csv::split_line(text)) {
    const auto x = csv::to_number(f);
    if (!x) fail("{} '{}': not {} numbers", flag, text, n);
    v.push_back(*x);
  }
  if (v.size() != n) fail("{} '{}': not {} numbers", flag, text, n);
  return v;
}

// DSM - DTM, NaN where either has no value.
raster::Raster<float> height_above_ground(const std::string& dsm_path,
                                          const std::string& dtm_path) {
  const auto dsm = raster::RasterSource::open(dsm_path, raster::GridCheck::metric_north_up);
  const auto dtm = raster::RasterSource::open(dtm_path, raster::GridCheck::metric_north_up);
  raster::Raster<float> h = dsm.read_all();
  const raster::Raster<float> t = dtm.read_all();
  if (t.width() != h.width() || t.height() != h.height())
    fail("{}: not on the DSM's grid", dtm_path);
  for (std::size_t i = 0; i < h.data.size(); ++i) {
    const bool bad = (h.nodata && h.data[i] == *h.nodata) || (t.nodata && t.data[i] == *t.nodata);
    h.data[i] = bad ? NAN : h.data[i] - t.data[i];
  }
  h.nodata.reset();
  return h;
}

float sample(const raster::Raster<float>& h, double x, double y) {
  const auto& t = h.georef.transform;
  const auto c = static_cast<std::int64_t>(std::floor((x - t.origin_x) / t.cell_width_m));
  const auto r = static_cast<std::int64_t>(std::floor((t.origin_y - y) / t.cell_height_m));
  if (c < 0 || r < 0 || c >= h.width() || r >= h.height()) return NAN;
  return h.at(r, c);
}

double median(std::vector<double> v) {
  return v.empty() ? NAN : raster::percentile(std::move(v), 50);
}

int find_street(const std::string& dsm, const std::string& dtm, const std::string& box_text,
                double length, double max_half_width, double min_width, const std::string& output) {
  const auto box = numbers(box_text, 4, "--box");
  const raster::Raster<float> h = height_above_ground(dsm, dtm);
  const auto street = [&](double x, double y) {
    const float v = sample(h, x, y);
    return x >= box[0] && x <= box[2] && y >= box[1] && y <= box[3] && std::isfinite(v) &&
           std::fabs(v) <= 0.5f;
  };
  // Distance to the first building cell (>= 3 m above ground) along (ux, uy), or NaN.
  const auto facade = [&](double x, double y, double ux, double uy) -> double {
    for (double d = 0.5; d <= max_half_width; d += 0.5)
      if (const float v = sample(h, x + d * ux, y + d * uy); std::isfinite(v) && v >= 3.0f)
        return d;
    return NAN;
  };
  struct Best {
    double score = -1, x0 = 0, y0 = 0, az = 0, width = 0, shift = 0;
  } best;
  for (double x0 = box[0]; x0 <= box[2]; x0 += 4)
    for (double y0 = box[1]; y0 <= box[3]; y0 += 4) {
      if (!street(x0, y0)) continue;
      for (double az = 0; az < 180; az += 5) {
        const double ux = std::sin(az * M_PI / 180), uy = std::cos(az * M_PI / 180);
        int off_street = 0;
        for (double d = 0; d <= length && off_street <= length / 30; d += 1)
          off_street += !street(x0 + d * ux, y0 + d * uy);
        if (off_street > length / 30) continue;
        std::vector<double> left, right, widths;
        int both = 0, samples = 0;
        for (double d = 0; d <= length; d += 2, ++samples) {
          const double x = x0 + d * ux, y = y0 + d * uy;
          const double l = facade(x, y, -uy, ux), r = facade(x, y, uy, -ux);
          if (std::isfinite(l)) left.push_back(l);
          if (std::isfinite(r)) right.push_back(r);
          if (std::isfinite(l) && std::isfinite(r)) ++both, widths.push_back(l + r);
        }
        const double fraction = static_cast<double>(both) / samples;
        if (fraction < 0.5) continue;
        const double w = median(widths);
        if (w < min_width) continue;
        std::vector<double> deviation;
        for (double v : widths) deviation.push_back(std::fabs(v - w));
        const double score = fraction - 0.02 * median(deviation);
        if (score > best.score) best = {score, x0, y0, az, w, 0.5 * (median(left) - median(right))};
      }
    }
  if (best.score < 0)
    fail("{}: no straight street of {} m with buildings on both sides", dsm, length);
  const double ux = std::sin(best.az * M_PI / 180), uy = std::cos(best.az * M_PI / 180);
  const double cx = best.x0 - best.shift * uy, cy = best.y0 + best.shift * ux;
  std::ofstream out(output);
  out << "id,x,y\n"
      << fmt::format("a,{:.2f},{:.2f}\nb,{:.2f},{:.2f}\n", best.x0, best.y0, best.x0 + length * ux,
                     best.y0 + length * uy);
  if (!out) fail("{}: cannot write", output);
  std::cout << fmt::format("{:.2f},{:.2f},{:.2f},{:.2f} {:.1f} {:.0f} {:.2f}\n", cx, cy,
                           cx + length * ux, cy + length * uy, best.width, best.az, best.score);
  return 0;
}

int score(const std::string& dsm, const std::string& dtm, double ground, const std::string& profile,
          const std::string& road_text, double width, double depth, const std::string& label) {
  const auto r = numbers(road_text, 4, "--road");
  const mapping::Road road({{r[0], r[1]}, {r[2], r[3]}});
  raster::Raster<float> h;
  if (std::isfinite(ground)) {
    h = raster::RasterSource::open(dsm, raster::GridCheck::metric_north_up).read_all();
    for (float& v : h.data) v = (h.nodata && v == *h.nodata) ? NAN : v - static_cast<float>(ground);
    h.nodata.reset();
  } else {
    h = height_above_ground(dsm, dtm);
  }
  std::ifstream in(profile);
  if (!in) fail("{}: cannot open", profile);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<std::string>> rows;
  while (std::getline(in, line))
    if (auto f = csv::split_line(line); f.size() >= 5) rows.push_back(std::move(f));
  // The cell: the spacing of the first side's first two centres.
  if (rows.size() < 2) fail("{}: fewer than two cells", profile);
  const double cell = *csv::to_number(rows[1][1]) - *csv::to_number(rows[0][1]);
  std::vector<double> errors, signed_errors;
  std::size_t cells = 0, known = 0, truth_buildings = 0, found = 0, truth_empty = 0,
              false_found = 0;
  for (const auto& f : rows) {
    const double s = *csv::to_number(f[1]);
    const double sign = f[0] == "left" ? 1.0 : -1.0;
    const double near = sign * 0.5 * width, far = sign * (0.5 * width + depth);
    const raster::Ring ring{road.point(0, s - cell / 2, near), road.point(0, s + cell / 2, near),
                            road.point(0, s + cell / 2, far), road.point(0, s - cell / 2, far)};
    const double truth =
        raster::percentile(raster::cells_inside(h, raster::make_plan_polygon({ring})), 90);
    ++cells;
    if (f[2].empty() || !std::isfinite(truth)) continue;
    ++known;
    const double estimate = *csv::to_number(f[2]);
    if (truth >= 3) {
      ++truth_buildings;
      found += estimate >= 3;
      errors.push_back(std::fabs(estimate - truth));
      signed_errors.push_back(estimate - truth);
    } else {
      ++truth_empty;
      false_found += estimate >= 3;
    }
  }
  std::cout << fmt::format(
      "| {} | {} | {:.0f} % | {} | {:.2f} | {:.2f} | {:+.2f} | {:.0f} % | {:.0f} % |\n", label,
      cells, 100.0 * known / std::max<std::size_t>(cells, 1), truth_buildings, median(errors),
      raster::percentile(errors, 80), median(signed_errors),
      100.0 * found / std::max<std::size_t>(truth_buildings, 1),
      100.0 * false_found / std::max<std::size_t>(truth_empty, 1));
  return 0;
}

int flip(const std::string& input, double fraction, std::uint64_t seed, const std::string& output) {
  std::ifstream in(input);
  if (!in) fail("{}: cannot open", input);
  std::ofstream out(output);
  std::string line;
  std::getline(in, line);
  if (line.rfind("#", 0) == 0) {
    out << line << '\n';
    std::getline(in, line);
  }
  out << line << '\n';
  const auto header = csv::split_line(line);
  std::size_t state = header.size();
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == "state") state = i;
  if (state == header.size()) fail("{}: no state column", input);
  const CounterRng rng(seed);
  std::uint64_t row = 0;
  while (std::getline(in, line)) {
    auto f = csv::split_line(line);
    if (f.size() > state && rng.uniform(0, row++) < fraction)
      f[state] = (f[state] == "los" || f[state] == "diffracted") ? "nlos" : "los";
    for (std::size_t i = 0; i < f.size(); ++i) out << (i ? "," : "") << f[i];
    out << '\n';
  }
  if (!out) fail("{}: cannot write", output);
  return 0;
}

// A straight street of 100 m from (x0, y0) at `azimuth`, W0 = 20 m, W1 = 15 m, cuboids on the
// left at 0-30 m (12 m) and 45-100 m (20 m), on the right at 0-50 m (8 m), 50-70 m (16 m) and
// 70-100 m (25 m): footprints for `umbra simulate --footprints`, and the drive 20 m beyond
// either end.
int synthetic(const std::string& origin_text, double azimuth, const std::string& crs,
              const std::string& footprints, const std::string& waypoints) {
  const auto origin = numbers(origin_text, 2, "--origin");
  const double ux = std::sin(azimuth * M_PI / 180), uy = std::cos(azimuth * M_PI / 180);
  const mapping::Road road({{origin[0], origin[1]}, {origin[0] + 100 * ux, origin[1] + 100 * uy}});
  struct Block {
    double s0, s1, height;
    bool left;
  };
  const Block blocks[] = {{0, 30, 12, true},
                          {45, 100, 20, true},
                          {0, 50, 8, false},
                          {50, 70, 16, false},
                          {70, 100, 25, false}};
  std::ofstream out(footprints);
  out << fmt::format(
      R"({{"type":"FeatureCollection","crs":{{"type":"name","properties":{{"name":"{}"}}}},"features":[)",
      crs);
  for (std::size_t i = 0; i < std::size(blocks); ++i) {
    const Block& b = blocks[i];
    const double sign = b.left ? 1 : -1, near = sign * 10, far = sign * 25;
    const mapping::PlanPoint p[4] = {road.point(0, b.s0, near), road.point(0, b.s1, near),
                                     road.point(0, b.s1, far), road.point(0, b.s0, far)};
    out << (i ? "," : "")
        << fmt::format(
               R"({{"type":"Feature","properties":{{"height":{}}},"geometry":{{"type":"Polygon","coordinates":[[)",
               b.height);
    for (int k = 0; k <= 4; ++k)
      out << (k ? "," : "") << fmt::format("[{:.3f},{:.3f}]", p[k % 4][0], p[k % 4][1]);
    out << "]]}}";
  }
  out << "]}\n";
  std::ofstream wp(waypoints);
  const auto a = road.point(0, -20, 0), b = road.point(0, 120, 0);
  wp << fmt::format("id,x,y\na,{:.3f},{:.3f}\nb,{:.3f},{:.3f}\n", a[0], a[1], b[0], b[1]);
  std::cout << fmt::format("{:.3f},{:.3f},{:.3f},{:.3f}\n", origin[0], origin[1],
                           origin[0] + 100 * ux, origin[1] + 100 * uy);
  if (!out || !wp) fail("cannot write {} / {}", footprints, waypoints);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Road-side cuboid evaluation"};
  app.require_subcommand(1);
  std::string dsm, dtm, box, output, profile, road, label, input;
  double length = 150, half_width = 30, min_width = 10, width = 0, depth = 0, fraction = 0;
  std::uint64_t seed = 1;
  CLI::App* street = app.add_subcommand("street");
  street->add_option("dsm", dsm)->required();
  street->add_option("dtm", dtm)->required();
  street->add_option("--box", box)->required();
  street->add_option("--length", length);
  street->add_option("--max-half-width", half_width);
  street->add_option("--min-width", min_width);
  street->add_option("-o", output)->required();
  CLI::App* sc = app.add_subcommand("score");
  sc->add_option("dsm", dsm)->required();
  sc->add_option("dtm", dtm)->required();
  sc->add_option("profile", profile)->required();
  sc->add_option("--road", road)->required();
  sc->add_option("--road-width", width)->required();
  sc->add_option("--depth", depth)->required();
  sc->add_option("--label", label);
  CLI::App* fl = app.add_subcommand("flip");
  fl->add_option("input", input)->required();
  fl->add_option("--fraction", fraction)->required();
  fl->add_option("--seed", seed);
  fl->add_option("-o", output)->required();
  std::string origin, crs = "urn:ogc:def:crs:EPSG::3007", waypoints;
  double azimuth = 0;
  CLI::App* syn = app.add_subcommand("synthetic");
  syn->add_option("--origin", origin)->required();
  syn->add_option("--azimuth", azimuth);
  syn->add_option("--crs", crs);
  syn->add_option("-o", output)->required();
  syn->add_option("--waypoints", waypoints)->required();
  double ground = NAN;
  sc->add_option("--ground-height", ground, "Flat ground instead of DTM (give DTM as -)");
  CLI11_PARSE(app, argc, argv);
  try {
    if (street->parsed()) return find_street(dsm, dtm, box, length, half_width, min_width, output);
    if (sc->parsed()) return score(dsm, dtm, ground, profile, road, width, depth, label);
    if (syn->parsed()) return synthetic(origin, azimuth, crs, output, waypoints);
    return flip(input, fraction, seed, output);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "roadside_eval: %s\n", e.what());
    return 1;
  }
}

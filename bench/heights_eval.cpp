// Scores `umbra heights` output against a DSM: per footprint the truth is the 90th percentile of
// the DSM inside it minus the median of the DTM there (footprints at least --min-height tall);
// prints, per method, the median and 90th percentile of |error| over the footprints with an
// estimate, the bias, and how many had one; with --by-signals, the same per band of contributing
// signals (the paper's Fig. 12 question); with --errors, every scored row as CSV
// (id,method,truth_m,height_m,error_m,signals,area_m2) for finding where a method fails.
//   heights_eval --heights h.csv --footprints f.geojson --dsm dsm.tif --dtm dtm.tif [--by-signals]
//                [--errors rows.csv]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "raster/building_footprints.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"
#include "raster/gdal_io.hpp"

using namespace umbra;

int main(int argc, char** argv) {
  std::string heights, footprints, dsm_path, dtm_path, errors_path, label = "-";
  double min_height = 2.5;
  bool by_signals = false;
  CLI::App app("Score umbra heights against a DSM");
  app.add_option("--heights", heights)->required();
  app.add_option("--footprints", footprints)->required();
  app.add_option("--dsm", dsm_path)->required();
  app.add_option("--dtm", dtm_path)->required();
  app.add_option("--min-height", min_height);
  app.add_option("--label", label, "First column of every row");
  app.add_flag("--by-signals", by_signals);
  app.add_option("--errors", errors_path, "Write every scored row as CSV");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto dsm = raster::RasterSource::open(dsm_path, raster::GridCheck::any).read_all();
    const auto dtm = raster::RasterSource::open(dtm_path, raster::GridCheck::any).read_all();
    const raster::BuildingSet set = raster::read_buildings(footprints, {});
    std::map<std::string, double> truth, area;
    for (const raster::Building& b : set.buildings) {
      const raster::PlanPolygon p = raster::make_plan_polygon(b.rings);
      const std::vector<double> cells = raster::cells_inside(dsm, p);
      const double roof = raster::percentile(cells, 90);
      const double ground = raster::percentile(raster::cells_inside(dtm, p), 50);
      if (!(roof - ground >= min_height)) continue;  // NaN: outside the DSM
      truth[b.id] = roof - ground;
      area[b.id] = static_cast<double>(cells.size()) * dsm.georef.transform.cell_width_m *
                   dsm.georef.transform.cell_height_m;
    }
    std::ofstream errors;
    if (!errors_path.empty()) {
      errors.open(errors_path);
      if (!errors) throw Error(errors_path + ": cannot write");
      errors << "id,method,truth_m,height_m,error_m,signals,area_m2\n";
    }
    std::ifstream in(heights);
    std::string line;
    std::getline(in, line);
    struct Row {
      double error;
      double signals;
    };
    std::map<std::string, std::vector<Row>> rows;
    std::map<std::string, std::size_t> missing;
    std::vector<std::string> order;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
      if (f.size() < 6) continue;
      if (std::find(order.begin(), order.end(), f[1]) == order.end()) order.push_back(f[1]);
      const auto t = truth.find(f[0]);
      if (t == truth.end()) continue;
      if (f[2].empty()) {
        ++missing[f[1]];
        continue;
      }
      rows[f[1]].push_back({std::stod(f[2]) - t->second, std::stod(f[5])});
      if (errors.is_open())
        errors << fmt::format("{},{},{:.2f},{},{:.2f},{},{:.0f}\n", f[0], f[1], t->second, f[2],
                              std::stod(f[2]) - t->second, f[5], area[f[0]]);
    }
    const auto stats = [](const std::vector<Row>& r) {
      std::vector<double> a, e;
      for (const Row& x : r) a.push_back(std::abs(x.error)), e.push_back(x.error);
      return fmt::format("{:.2f} | {:.2f} | {:+.2f} | {}", raster::percentile(a, 50),
                         raster::percentile(a, 90), raster::percentile(e, 50), r.size());
    };
    for (const std::string& m : order) {
      std::cout << fmt::format("| {} | {} | {} | {} |\n", label, m, stats(rows[m]), missing[m]);
      if (!by_signals) continue;
      for (const auto& [lo, hi] : std::vector<std::pair<double, double>>{
               {0, 100}, {100, 300}, {300, 1000}, {1000, 3000}, {3000, 1e12}}) {
        std::vector<Row> band;
        for (const Row& r : rows[m])
          if (r.signals >= lo && r.signals < hi) band.push_back(r);
        if (!band.empty())
          std::cout << fmt::format("| {} signals {:g}-{:g} | {} | {} | |\n", label, lo,
                                   hi > 1e11 ? INFINITY : hi, m, stats(band));
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "heights_eval: " << e.what() << "\n";
    return 1;
  }
}

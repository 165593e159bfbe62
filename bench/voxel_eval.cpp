// Scores a voxel height raster (umbra voxel --height-raster) against a DSM and terrain model:
// per footprint, the estimated LOD1 height (umbra's per-footprint median) against the roof =
// the 90th percentile of the DSM inside the footprint; per voxel column with evidence, the LOD1
// solid (terrain .. estimated height) against the DSM's solid (terrain .. DSM): voxel precision
// and recall; over the open ground (the DSM within 0.5 m of the terrain), the share of columns
// estimated more than 2 m above the terrain and their median excess; how many of the small
// footprints (--small-columns: columns with evidence) are off by more than --far-m (the p90
// bound of the voxel issue's target). Prints one JSON object.
//   voxel_eval --heights H.tif --dsm DSM.tif --dtm DTM.tif --footprints F [--min-height 2.5]
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"
#include "raster/footprints.hpp"
#include "raster/gdal_io.hpp"

using namespace umbra;

namespace {

using raster::percentile;

float sample(const raster::Raster<float>& r, double x, double y) {
  const CellIndex c = r.georef.transform.cell_at(x, y);
  if (c.row < 0 || c.col < 0 || c.row >= r.height() || c.col >= r.width()) return NAN;
  return r.data[static_cast<std::size_t>(c.row * r.width() + c.col)];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("voxel_eval");
  std::string heights_path, dsm_path, dtm_path, footprints_path;
  double min_height = 2.5;
  std::string row_label, per_footprint_path;
  app.add_option("--heights", heights_path)->required();
  app.add_option("--dsm", dsm_path)->required();
  app.add_option("--dtm", dtm_path)->required();
  app.add_option("--footprints", footprints_path)->required();
  app.add_option("--min-height", min_height,
                 "Footprints lower than this above the terrain are left out");
  app.add_option("--markdown-row", row_label,
                 "Print one Markdown table row (label, median and p90 abs error, precision, "
                 "recall) instead of JSON");
  std::size_t small_columns = 25;
  double far_m = 3.0;
  app.add_option("--small-columns", small_columns,
                 "Footprints of at most this many columns with evidence count as small")
      ->capture_default_str();
  app.add_option("--far-m", far_m, "A footprint is far off when its |error| exceeds this")
      ->capture_default_str();
  app.add_option("--per-footprint", per_footprint_path,
                 "Also write one CSV row per scored footprint (index, roof, ground, estimate, "
                 "error, columns with evidence, rays)");
  CLI11_PARSE(app, argc, argv);
  try {
    const auto hs = raster::RasterSource::open(heights_path, raster::GridCheck::any);
    const raster::Raster<float> height = hs.read_all(1), rays = hs.read_all(4);
    const raster::Raster<float> dsm =
        raster::RasterSource::open(dsm_path, raster::GridCheck::any).read_all();
    const raster::Raster<float> dtm =
        raster::RasterSource::open(dtm_path, raster::GridCheck::any).read_all();
    raster::FootprintFields fields;
    fields.height.clear();
    const raster::FootprintSet fp = raster::read_footprints(footprints_path, fields);

    // Per footprint: roof from the DSM cells inside it, estimate from the height raster's
    // columns inside it that some ray crossed.
    std::vector<double> errors, abs_errors;
    std::size_t scored = 0, without_evidence = 0, low = 0, small = 0, small_far = 0;
    std::ofstream per_footprint;
    if (!per_footprint_path.empty()) {
      per_footprint.open(per_footprint_path);
      per_footprint << "footprint,roof_m,ground_m,estimate_m,error_m,columns,rays\n";
    }
    std::size_t index = 0;
    for (const raster::Footprint& f : fp.footprints) {
      const std::size_t this_index = index++;
      const raster::PlanPolygon poly = raster::make_plan_polygon(f.rings);
      std::vector<double> roof, ground, est;
      double est_rays = 0;
      // The height raster's columns inside it that some ray crossed, and the rays through them.
      raster::for_each_cell_inside(height.georef, poly, [&](std::size_t i) {
        if (!(rays.data[i] > 0) || !std::isfinite(height.data[i])) return;
        est.push_back(height.data[i]);
        est_rays += rays.data[i];
      });
      roof = raster::cells_inside(dsm, poly);
      ground = raster::cells_inside(dtm, poly);
      if (roof.empty()) continue;
      const double roof_m = percentile(roof, 90), ground_m = percentile(ground, 10);
      if (roof_m - ground_m < min_height) {
        ++low;
        continue;
      }
      if (est.empty()) {
        ++without_evidence;
        continue;
      }
      const double e = percentile(est, 50) - roof_m;
      errors.push_back(e);
      abs_errors.push_back(std::fabs(e));
      ++scored;
      if (est.size() <= small_columns) {
        ++small;
        small_far += std::fabs(e) > far_m;
      }
      if (per_footprint.is_open()) {
        per_footprint << fmt::format("{},{:.2f},{:.2f},{:.2f},{:.2f},{},{:.0f}\n", this_index,
                                     roof_m, ground_m, percentile(est, 50), e, est.size(),
                                     est_rays);
      }
    }
    // Columns: LOD1 solid from the terrain up to the estimate against the DSM's.
    double both = 0, predicted = 0, truth = 0;
    // Open ground (the DSM within 0.5 m of the terrain: streets, yards): how high the map
    // stands there. A map can trade its roofs against its streets; precision weighs a raised
    // street column by its few voxels, this counts it.
    constexpr double kOpenGround = 0.5;  // m of DSM over the terrain
    constexpr double kRaised = 2.0;      // m of estimate over the terrain
    std::vector<double> open_excess;
    const raster::GeoTransform& t = height.georef.transform;
    for (std::int64_t row = 0; row < height.height(); ++row)
      for (std::int64_t col = 0; col < height.width(); ++col) {
        const auto i = static_cast<std::size_t>(row * height.width() + col);
        if (!(rays.data[i] > 0) || !std::isfinite(height.data[i])) continue;
        const double x = t.col_centre_x(col), y = t.row_centre_y(row);
        const double s = sample(dsm, x, y), g = sample(dtm, x, y);
        if (!std::isfinite(s) || !std::isfinite(g)) continue;
        if (s - g < kOpenGround) open_excess.push_back(height.data[i] - g);
        const double h = std::max<double>(height.data[i], g);
        predicted += h - g;
        truth += std::max(s, g) - g;
        both += std::max(0.0, std::min(h, std::max(s, g)) - g);
      }
    nlohmann::ordered_json doc;
    doc["footprints_scored"] = scored;
    doc["footprints_without_evidence"] = without_evidence;
    doc["footprints_below_min_height"] = low;
    doc["roof_error_median_abs_m"] = percentile(abs_errors, 50);
    doc["roof_error_p90_abs_m"] = percentile(abs_errors, 90);
    doc["roof_error_median_m"] = percentile(errors, 50);
    doc["voxel_precision"] = predicted > 0 ? both / predicted : NAN;
    doc["voxel_recall"] = truth > 0 ? both / truth : NAN;
    doc["open_columns"] = open_excess.size();
    const auto raised = std::count_if(open_excess.begin(), open_excess.end(),
                                      [&](double e) { return e > kRaised; });
    doc["open_columns_raised_share"] =
        open_excess.empty() ? NAN
                            : static_cast<double>(raised) / static_cast<double>(open_excess.size());
    doc["open_column_median_excess_m"] = percentile(open_excess, 50);
    doc["small_footprints_scored"] = small;
    doc["small_footprints_far_off"] = small_far;
    if (!row_label.empty())
      std::cout << fmt::format("| {} | {:.2f} m | {:.1f} m | {:.2f} | {:.2f} |\n", row_label,
                               percentile(abs_errors, 50), percentile(abs_errors, 90),
                               predicted > 0 ? both / predicted : NAN,
                               truth > 0 ? both / truth : NAN);
    else
      std::cout << doc.dump() << "\n";
  } catch (const std::exception& e) {
    std::cerr << "voxel_eval: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

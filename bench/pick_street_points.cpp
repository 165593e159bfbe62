// Picks street-level points of a DSM for the r.horizon comparison: cells where the DSM is
// within --tolerance of the terrain model (no building, no tree), outside every footprint,
// and at least --margin cells from the DSM edge, on a regular lattice of --every cells.
// Writes CSV id,x,y in the DSM's CRS.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>

#include "core/error.hpp"
#include "raster/gdal_io.hpp"
#include "raster/target_mask.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  CLI::App app{"Street-level points of a DSM for horizon comparisons"};
  std::string dsm_path, dem_path, footprints, output;
  int every = 10, margin = 5;
  double tolerance = 0.5;
  app.add_option("dsm", dsm_path)->required();
  app.add_option("dem", dem_path)->required();
  app.add_option("footprints", footprints)->required();
  app.add_option("-o", output)->required();
  app.add_option("--every", every);
  app.add_option("--margin", margin);
  app.add_option("--tolerance", tolerance);
  CLI11_PARSE(app, argc, argv);
  try {
    const auto dsm = raster::RasterSource::open(dsm_path, raster::GridCheck::metric_north_up);
    const auto dem = raster::RasterSource::open(dem_path, raster::GridCheck::metric_north_up);
    const auto& g = dsm.georef();
    const auto surface = dsm.read_all(), terrain = dem.read_all();
    const auto buildings = raster::TargetMask::open(footprints, g).read(0, 0, g.width, g.height);
    std::FILE* out = std::fopen(output.c_str(), "w");
    if (out == nullptr) fail("{}: cannot write", output);
    std::fprintf(out, "id,x,y\n");
    int n = 0;
    for (std::int64_t r = margin; r < g.height - margin; r += every)
      for (std::int64_t c = margin; c < g.width - margin; c += every) {
        const float s = surface.at(r, c), t = terrain.at(r, c);
        if (std::isnan(s) || std::isnan(t) || std::fabs(s - t) > tolerance) continue;
        if (buildings[r * g.width + c] != 0) continue;
        std::fprintf(out, "p%d,%.3f,%.3f\n", n++, g.transform.col_centre_x(c),
                     g.transform.row_centre_y(r));
      }
    std::fclose(out);
    fmt::print(stderr, "{} street-level points written to {}\n", n, output);
  } catch (const Error& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
}

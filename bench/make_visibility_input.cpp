// Writes a synthetic observation table for `umbra visibility` timing: N distinct receiver
// positions spread over a DSM's valid cells, M satellites each (random az/el, some missing).
//   make_visibility_input DSM N M OUT.csv
#include <ogr_spatialref.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>

#include "gnss/observations.hpp"
#include "raster/gdal_io.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  if (argc != 5) {
    std::fprintf(stderr, "usage: make_visibility_input DSM POSITIONS SATS_PER_POSITION OUT.csv\n");
    return 2;
  }
  const auto dsm = raster::RasterSource::open(argv[1], raster::GridCheck::metric_north_up);
  const raster::Raster<float> h = dsm.read_all();
  const int positions = std::atoi(argv[2]), sats = std::atoi(argv[3]);
  OGRSpatialReference source, ecef;
  source.importFromWkt(dsm.georef().crs_wkt.c_str());
  ecef.importFromEPSG(4978);
  source.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  ecef.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&source, &ecef));
  std::mt19937_64 rng(7);
  std::ofstream out(argv[4]);
  gnss::write_observation_csv_header(out);
  const auto& g = dsm.georef();
  for (int p = 0; p < positions;) {
    const std::int64_t r = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(g.height));
    const std::int64_t c = static_cast<std::int64_t>(rng() % static_cast<std::uint64_t>(g.width));
    if (std::isnan(h.at(r, c))) continue;
    double x = g.transform.col_centre_x(c) + 0.01 * (p % 7), y = g.transform.row_centre_y(r);
    double z = h.at(r, c);
    t->Transform(1, &x, &y, &z);
    for (int s = 0; s < sats; ++s) {
      gnss::Observation o;
      o.time = 1e9 + p;
      o.sat = {gnss::System::gps, s + 1};
      o.az_deg = static_cast<double>(rng() % 3600) / 10.0;
      o.el_deg = 5.0 + static_cast<double>(rng() % 850) / 10.0;
      o.cn0_dbhz = rng() % 4 == 0 ? NAN : 20.0 + static_cast<double>(rng() % 300) / 10.0;
      o.received = !std::isnan(o.cn0_dbhz);
      o.receiver = gnss::Vec3(x, y, z);
      gnss::write_observation_csv_row(out, o);
    }
    ++p;
  }
  return 0;
}

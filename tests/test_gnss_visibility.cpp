// Predicted visibility: observations against the SEM at their receiver, on a DSM in UTM.
#include <fmt/format.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <array>
#include <fstream>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/geodesy.hpp"
#include "gnss/map_observations.hpp"
#include "gnss/observation_csv.hpp"
#include "gnss/orbits.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/visibility.hpp"
#include "raster/sem_points.hpp"
#include "raster/visible_satellites.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using namespace gnss;

// A flat DSM in UTM 33N (EPSG:32633) with the receiver at the centre of cell (50, 50) and a
// 17.32 m wall 10 m east of it: the mask is atan(17.32 / 10) = 60 deg towards the east.
struct Scene {
  test::TempDir dir;
  std::filesystem::path dsm_path = dir / "dsm.tif";
  Vec3 receiver;
};

void make_scene(Scene& s) {
  const Geodetic where{52.5096, 13.3762, 40.0};
  s.receiver = ecef_from_geodetic(where);
  OGRSpatialReference wgs84, utm;
  wgs84.importFromEPSG(4326);
  utm.importFromEPSG(32633);
  wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  utm.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> t(OGRCreateCoordinateTransformation(&wgs84, &utm));
  double x = where.lon_deg, y = where.lat_deg;
  ASSERT_TRUE(t->Transform(1, &x, &y));
  raster::Raster<float> dsm = test::flat_dsm(101, 101, 0.0f);
  for (int r = 30; r <= 70; ++r) dsm.at(r, 60) = 17.3205f;
  const double gt[6] = {x - 50.5, 1.0, 0.0, y + 50.5, 0.0, -1.0};
  char* wkt = nullptr;
  utm.exportToWkt(&wkt);
  test::write_test_geotiff(s.dsm_path, dsm, gt, wkt);
  CPLFree(wkt);
}

TEST(Visibility, PointsOffTheDsmOrOnNodataAreSkippedInOneRead) {
  test::TempDir dir;
  raster::Raster<float> r = test::flat_dsm(40, 40, 0.0f);
  r.nodata = -9999.0;
  r.at(10, 10) = -9999.0f;
  for (int row = 0; row < 40; ++row) r.at(row, 30) = 20.0f;  // a wall to the east
  test::write_test_geotiff(dir / "d.tif", r);
  const auto dsm = raster::RasterSource::open(dir / "d.tif", raster::GridCheck::metric_north_up);
  const auto& g = dsm.georef().transform;
  const std::vector<raster::WorldPoint> pts{{"ok", g.col_centre_x(20), g.row_centre_y(20)},
                                            {"nodata", g.col_centre_x(10), g.row_centre_y(10)},
                                            {"off", g.origin_x - 5, g.origin_y + 5}};
  kernels::SemSettings settings;
  settings.azimuth_step_deg = 90;
  auto backend = kernels::make_cpu_backend();
  const auto masks = raster::sem_at_points_or_skip(dsm, pts, settings, *backend);
  ASSERT_EQ(masks.size(), 3u);
  ASSERT_TRUE(masks[0]);
  EXPECT_FALSE(masks[1]);
  EXPECT_FALSE(masks[2]);
  // The kept point's mask is the refusing version's: atan(20 / 10) east.
  const auto strict = raster::sem_at_points(dsm, std::span(pts).first(1), settings, *backend);
  EXPECT_EQ(masks[0]->elevation_deg, strict[0].elevation_deg);
  EXPECT_NEAR(masks[0]->elevation_deg[1], rad_to_deg(std::atan(20.0 / 10.0)), 0.01);
  EXPECT_THROW(raster::sem_at_points(dsm, std::span(pts).subspan(1, 1), settings, *backend), Error);
}

TEST(Visibility, ObservationsBehindTheWallArePredictedBlocked) {
  Scene s;
  make_scene(s);
  const Vec3 far_away = ecef_from_geodetic({52.6, 13.5, 40.0});
  std::vector<Observation> obs = {
      {100.0, {System::gps, 1}, 90.0, 30.0, 35.0, s.receiver},        // behind the wall, received
      {100.0, {System::gps, 2}, 270.0, 30.0, 45.0, s.receiver},       // open sky to the west
      {100.0, {System::gps, 3}, 90.0, 70.0, NAN, s.receiver, false},  // above the wall, missing
      {101.0, {System::gps, 1}, 91.0, 29.0, NAN, s.receiver, false},  // behind the wall, missing
      {101.0, {System::gps, 2}, 270.0, 30.0, 44.0, far_away},         // off the DSM
  };
  const auto dsm = raster::RasterSource::open(s.dsm_path, raster::GridCheck::metric_north_up);
  kernels::SemSettings settings;
  auto backend = kernels::make_cpu_backend();
  const VisibilityResult r = predict_visibility(dsm, obs, settings, *backend);
  EXPECT_EQ(r.positions, 2u);  // the receiver once, the far point once
  EXPECT_EQ(r.outside, 1u);
  ASSERT_EQ(r.rows.size(), 5u);
  EXPECT_NEAR(r.rows[0].mask_deg, 60.0, 1e-3);
  EXPECT_EQ(r.rows[0].predicted, Predicted::blocked);
  EXPECT_NEAR(r.rows[1].mask_deg, 0.0, 1e-9);
  EXPECT_EQ(r.rows[1].predicted, Predicted::los);
  EXPECT_EQ(r.rows[2].predicted, Predicted::los);
  EXPECT_EQ(r.rows[3].predicted, Predicted::blocked);
  EXPECT_EQ(r.rows[4].predicted, Predicted::outside);
  // The receiver lands on the centre of cell (50, 50).
  const auto& g = dsm.georef().transform;
  EXPECT_NEAR(r.rows[0].x, g.col_centre_x(50), 1e-6);
  EXPECT_NEAR(r.rows[0].y, g.row_centre_y(50), 1e-6);
  ASSERT_EQ(r.satellites.size(), 3u);
  const SatelliteVisibility& g01 = r.satellites[0];
  EXPECT_EQ(g01.sat.str(), "G01");
  EXPECT_EQ(g01.rows, 2u);
  EXPECT_EQ(g01.received, 1u);
  EXPECT_EQ(g01.below_mask, 2u);
  EXPECT_EQ(g01.received_below, 1u);
  EXPECT_DOUBLE_EQ(g01.cn0_sum_below, 35.0);
  const SatelliteVisibility& g02 = r.satellites[1];
  EXPECT_EQ(g02.rows, 1u);  // its off-DSM epoch does not count
  EXPECT_DOUBLE_EQ(g02.cn0_sum_above, 45.0);
}

TEST(Visibility, CliWritesRowsAndTheSatelliteTable) {
  Scene s;
  make_scene(s);
  const auto csv = s.dir / "obs.csv";
  {
    std::ofstream out(csv);
    write_observation_csv_header(out);
    for (int k = 0; k < 10; ++k)
      write_observation_csv_row(out, {gps_from_week_tow(1900, 1000.0 + k),
                                      {System::galileo, 5},
                                      90.0,
                                      20.0 + 5.0 * k,
                                      k % 2 ? NAN : 40.0,
                                      s.receiver,
                                      k % 2 == 0});
  }
  ASSERT_EQ(read_observation_csv(csv).size(), 10u);
  const auto table = s.dir / "sats.csv";
  const auto rows = s.dir / "rows.csv";
  const auto r = test::run_umbra("-q visibility " + s.dsm_path.string() + " " + csv.string() +
                                 " -o " + rows.string() + " --table " + table.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(table);
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  EXPECT_EQ(header,
            "sat,epochs,received,observation_rate_pct,below_mask_pct,received_below_mask,"
            "cn0_above_mask_dbhz,cn0_below_mask_dbhz");
  // Elevations 20..65 behind a 60 deg wall: 20..55 (8 epochs) below; received k = 0,2,4,6,8.
  EXPECT_EQ(line, "E05,10,5,50.0,80.0,4,40.00,40.00");
}

// Reads one RGB pixel of a PNG through GDAL.
std::array<int, 3> pixel(const std::filesystem::path& png, int x, int y) {
  auto* ds = static_cast<GDALDataset*>(GDALOpen(png.c_str(), GA_ReadOnly));
  std::array<int, 3> rgb{};
  for (int b = 0; b < 3; ++b) {
    std::uint8_t v = 0;
    EXPECT_EQ(ds->GetRasterBand(b + 1)->RasterIO(GF_Read, x, y, 1, 1, &v, 1, 1, GDT_Byte, 0, 0),
              CE_None);
    rgb[static_cast<std::size_t>(b)] = v;
  }
  GDALClose(ds);
  return rgb;
}

TEST(Visibility, SkyplotDrawsTracksColouredByCn0AndMarksMissingEpochs) {
  Scene s;
  make_scene(s);
  const auto csv = s.dir / "obs.csv";
  {
    std::ofstream out(csv);
    write_observation_csv_header(out);
    write_observation_csv_row(
        out, {gps_from_week_tow(1900, 10.0), {System::gps, 2}, 270.0, 30.0, 45.0, s.receiver});
    write_observation_csv_row(
        out, {gps_from_week_tow(1900, 10.0), {System::gps, 3}, 0.0, 90.0, NAN, s.receiver, false});
  }
  const auto png = s.dir / "sky.png";
  const auto r = test::run_umbra("-q skyplot " + s.dsm_path.string() + " " + csv.string() + " -o " +
                                 png.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // 640 px plot under a 30 px title: centre (320, 350), horizon radius 256 px, radius
  // proportional to the zenith angle. G02 at az 270, el 30: 170.7 px west of the centre.
  const auto received = pixel(png, 320 - 171, 350);
  EXPECT_FALSE(received[0] == received[1] && received[1] == received[2])
      << "a C/N0 colour expected, got grey " << received[0];
  // G03 at the zenith, missing: the grey cross (120, 120, 120) at the centre.
  EXPECT_EQ(pixel(png, 320, 350), (std::array<int, 3>{120, 120, 120}));
  // The wall: the sky east of the zenith below 60 deg is shaded (190), open sky white.
  EXPECT_EQ(pixel(png, 320 + 200, 362), (std::array<int, 3>{190, 190, 190}));  // off the E spoke
  EXPECT_EQ(pixel(png, 320 - 100, 350 + 100)[0], 255);
}

TEST(VisibleSatellites, DopOfAZenithAndThreeHorizonSatellitesIsTheHandValue) {
  // G^T G = diag(1.5, 1.5) (+) [[1, 1], [1, 4]]: PDOP = sqrt(8/3), GDOP = sqrt(3).
  const std::vector<float> open(360, -1.0f);
  raster::SkyEpochs sky;
  sky.cutoff_deg = 0.0;
  sky.directions = {{{0.0, 90.0}, {0.0, 1e-9}, {120.0, 1e-9}, {240.0, 1e-9}}};
  const auto v = raster::visible_satellite_stats(open, 1.0, sky);
  EXPECT_EQ(v.mean_count, 4.0f);
  EXPECT_NEAR(v.mean_pdop, std::sqrt(8.0 / 3.0), 1e-6);
  EXPECT_NEAR(v.mean_gdop, std::sqrt(3.0), 1e-6);
  // A mask that hides the satellite at azimuth 120: three left, no DOP; the mean over two
  // epochs counts 3.5 satellites.
  std::vector<float> wall = open;
  for (int a = 100; a <= 140; ++a) wall[a] = 30.0f;
  sky.directions.push_back(sky.directions[0]);
  sky.directions[1][2][1] = 45.0;  // in the second epoch that satellite is above the wall
  const auto w = raster::visible_satellite_stats(wall, 1.0, sky);
  EXPECT_EQ(w.mean_count, 3.5f);
  EXPECT_GT(w.mean_gdop, w.mean_pdop);  // DOP only from the second epoch
}

TEST(VisibleSatellites, BulkRasterCountsTheSatellitesAboveEachCellsMask) {
  Scene s;
  make_scene(s);
  const auto out = s.dir / "visible.tif";
  const auto nav = (test::data_dir() / "gnss/smartloc_berlin/brdc1580.16n").string();
  const auto r =
      test::run_umbra("-q sem " + s.dsm_path.string() + " --all --visible-count " + out.string() +
                      " --nav " + nav + " --time 2016-06-06T11:10:00 --sat-cutoff 5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Brute force over cells on both sides of the wall and along it: each cell's own mask, the
  // satellites' directions from the DSM's centre (the receiver), turned into grid azimuths by
  // the transverse-Mercator convergence gamma = atan(tan(lon - 15) sin(lat)) of UTM 33.
  gnss::BroadcastOrbits orbits;
  orbits.add(gnss::read_rinex_nav(nav));
  orbits.finish();
  const auto dsm = raster::RasterSource::open(s.dsm_path, raster::GridCheck::metric_north_up);
  const auto& g = dsm.georef().transform;
  const double gamma =
      rad_to_deg(std::atan(std::tan(deg_to_rad(13.3762 - 15.0)) * std::sin(deg_to_rad(52.5096))));
  EXPECT_NEAR(gnss::dsm_grid_convergence_deg(dsm), gamma, 0.01);
  const GpsSeconds t = gps_from_calendar({2016, 6, 6, 11, 10, 0.0});
  std::vector<AzEl> sky;
  for (const SatId& sat : orbits.satellites())
    if (const auto p = position_seen_from(orbits, sat, t, s.receiver))
      sky.push_back(azimuth_elevation(s.receiver, *p));
  std::vector<raster::WorldPoint> cells;
  for (int row : {30, 50, 70})
    for (int col : {0, 20, 40, 50, 55, 59, 61, 65, 80, 100})
      cells.push_back({fmt::format("{}_{}", row, col), g.col_centre_x(col), g.row_centre_y(row)});
  kernels::SemSettings settings;
  auto backend = kernels::make_cpu_backend();
  const auto masks = raster::sem_at_points(dsm, cells, settings, *backend);
  const auto visible = raster::RasterSource::open(out, raster::GridCheck::any);
  EXPECT_EQ(visible.band_count(), 3);
  int open_sky = 0;
  for (const AzEl& ae : sky) open_sky += ae.el_deg > 5.0;
  int hidden = 0;
  for (const auto& m : masks) {
    int expected = 0;
    for (const AzEl& ae : sky) {
      const int a = static_cast<int>(std::lround(ae.az_deg - gamma + 360.0)) % 360;
      expected += ae.el_deg > std::max(5.0, static_cast<double>(m.elevation_deg[a]));
    }
    hidden += open_sky - expected;
    EXPECT_EQ(visible.read_window(m.cell.row, m.cell.col, 1, 1, 1).data[0],
              static_cast<float>(expected))
        << "cell " << m.point.id;
  }
  EXPECT_GT(hidden, 0);  // the wall hides some satellites from some cells
}

// The map-frame table: UTM 33N (central meridian 15 E). On the central meridian grid north is
// true north; 3 degrees east of it at 52 N the convergence is close to the spherical
// approximation atan(tan(dlon) sin(lat)) = 2.365 deg, so a satellite due true north stands at
// grid azimuth 360 - 2.365.
TEST(MapObservations, ReceiversInTheCrsAndAzimuthsFromGridNorth) {
  const Vec3 on_meridian = ecef_from_geodetic({52.0, 15.0, 40.0});
  const Vec3 east = ecef_from_geodetic({52.0, 18.0, 40.0});
  std::vector<Observation> obs{
      {100.0, {System::gps, 1}, 0.0, 45.0, 40.0, on_meridian, true},
      {100.0, {System::gps, 2}, 90.0, 30.0, NAN, on_meridian, true},  // received, no C/N0
      {100.0, {System::gps, 3}, 0.0, 60.0, NAN, east, false},         // missing
      {101.0, {System::gps, 1}, 0.0, 45.0, 41.0, on_meridian, true}};
  const MapObservations m = place_observations(obs, "EPSG:32633", "test");
  ASSERT_EQ(m.size(), 4u);
  ASSERT_EQ(m.positions(), 2u);  // the repeated receiver once
  EXPECT_EQ(m.receiver, (std::vector<std::uint32_t>{0, 0, 1, 0}));
  EXPECT_NEAR(m.x[0], 500000.0, 1e-3);  // the false easting
  EXPECT_NEAR(m.z[0], 40.0, 1e-3);      // ellipsoidal height kept
  EXPECT_NEAR(m.convergence_deg[0], 0.0, 1e-9);
  const double expected =
      rad_to_deg(std::atan(std::tan(deg_to_rad(3.0)) * std::sin(deg_to_rad(52.0))));
  EXPECT_NEAR(m.convergence_deg[1], expected, 0.01);
  EXPECT_NEAR(m.grid_az_deg[2], 360.0 - m.convergence_deg[1], 1e-12);
  EXPECT_NEAR(m.grid_az_deg[1], 90.0, 1e-9);
  EXPECT_NEAR(m.tan_el[0], 1.0, 1e-12);
  EXPECT_EQ(m.received, (std::vector<std::uint8_t>{1, 1, 0, 1}));
  EXPECT_TRUE(std::isnan(m.cn0_dbhz[1]));
  EXPECT_DOUBLE_EQ(m.cn0_dbhz[3], 41.0);
  // A fixed convergence (a DSM tile's) applies to every receiver.
  const MapObservations fixed = place_observations(obs, "EPSG:32633", "test", 1.5);
  EXPECT_DOUBLE_EQ(fixed.grid_az_deg[2], 358.5);
}

}  // namespace
}  // namespace umbra

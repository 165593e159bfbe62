// The signal simulator: signal model, sky table, receivers, and the simulated states against the
// SEM.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/angles.hpp"
#include "core/error.hpp"
#include "gnss/dsm_frame.hpp"
#include "gnss/rinex_nav.hpp"
#include "gnss/time.hpp"
#include "raster/sem_points.hpp"
#include "sim/simulator.hpp"
#include "test_backends.hpp"
#include "test_support.hpp"

namespace umbra {
namespace {

const std::filesystem::path kNav =
    test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx";

const gnss::BroadcastOrbits& orbits() {
  static const gnss::BroadcastOrbits o = [] {
    gnss::BroadcastOrbits b;
    b.add(gnss::read_rinex_nav(kNav));
    b.finish();
    return b;
  }();
  return o;
}

gnss::GpsSeconds start_time() { return gnss::parse_gps_time("2016-06-06T11:00:00", "test"); }

// The DSM centre's sky over [t0, t0 + seconds].
gnss::SkyTable sky_for(const raster::RasterSource& dsm, double seconds) {
  const raster::Georef& g = dsm.georef();
  const gnss::Vec3 site = gnss::EcefToDsm(dsm).to_ecef(g.transform.col_centre_x(g.width / 2),
                                                       g.transform.row_centre_y(g.height / 2), 0);
  return gnss::SkyTable(orbits(), site, start_time(), start_time() + seconds + 30, 30);
}

std::vector<sim::SimulatedObservation> run(const raster::RasterSource& dsm,
                                           const sim::ReceiverPlan& plan,
                                           const sim::SimulationSettings& settings,
                                           double seconds) {
  const gnss::SkyTable sky = sky_for(dsm, seconds);
  const auto backend = kernels::make_cpu_backend();
  std::vector<sim::SimulatedObservation> rows;
  sim::simulate(dsm, sky, plan, settings, *backend,
                [&](std::span<const sim::SimulatedObservation> r) {
                  rows.insert(rows.end(), r.begin(), r.end());
                });
  return rows;
}

sim::SignalModel noiseless() {
  sim::SignalModel m;
  m.cn0_noise_sigma_db = 0;
  m.nlos_loss_sigma_db = 0;
  m.position_sigma_open_m = m.position_sigma_canyon_m = 0;
  return m;
}

TEST(SignalModel, KnifeEdgeLossIsItuP526) {
  // J(nu) = 6.9 + 20 log10(sqrt((nu - 0.1)^2 + 1) + nu - 0.1), 0 for nu <= -0.78.
  EXPECT_DOUBLE_EQ(sim::knife_edge_loss_db(-1.0), 0.0);
  EXPECT_NEAR(sim::knife_edge_loss_db(-0.78), 0.0, 0.01);
  EXPECT_NEAR(sim::knife_edge_loss_db(0.0), 6.9 + 20 * std::log10(std::sqrt(1.01) - 0.1), 1e-12);
  EXPECT_NEAR(sim::knife_edge_loss_db(0.0), 6.03, 0.01);  // the classic 6 dB at grazing
  EXPECT_NEAR(sim::knife_edge_loss_db(1.0), 13.93, 0.01);
}

TEST(SignalModel, StatesAndCn0FollowTheAngleBelowTheMask) {
  const sim::SignalModel m = noiseless();
  const sim::SignalDraws draws{0.9, 0, 0};  // 0.9 >= nlos_probability 0.5: no reflection
  // Well above the mask: the LOS C/N0 of the elevation, no loss.
  auto o = sim::simulate_signal(m, 30, 10, 20, draws);
  EXPECT_EQ(o.state, sim::SignalState::los);
  EXPECT_NEAR(o.cn0_dbhz, 25.2 + (39.7 - 25.2) * 0.5, 1e-9);
  // 2 deg below an edge 20 m away: nu = 20 tan(2 deg) sqrt(2 / (lambda 20)).
  o = sim::simulate_signal(m, 30, 32, 20, draws);
  EXPECT_EQ(o.state, sim::SignalState::diffracted);
  const double nu = 20 * std::tan(deg_to_rad(2.0)) * std::sqrt(2.0 / (m.wavelength_m * 20));
  EXPECT_NEAR(o.cn0_dbhz, 25.2 + 14.5 * 0.5 - sim::knife_edge_loss_db(nu), 1e-9);
  // Deeper than 5 deg: blocked unless a reflection is drawn.
  o = sim::simulate_signal(m, 30, 40, 20, draws);
  EXPECT_EQ(o.state, sim::SignalState::blocked);
  EXPECT_TRUE(std::isnan(o.cn0_dbhz));
  o = sim::simulate_signal(m, 30, 40, 20, {0.1, 0, 0});
  EXPECT_EQ(o.state, sim::SignalState::nlos);
  EXPECT_NEAR(o.cn0_dbhz, 25.2 + 14.5 * 0.5 - 10.0, 1e-9);
  // Below the receiver floor: not reported.
  sim::SignalModel weak = m;
  weak.cn0_floor_dbhz = 30;
  o = sim::simulate_signal(weak, 30, 40, 20, {0.1, 0, 0});
  EXPECT_EQ(o.state, sim::SignalState::nlos);
  EXPECT_TRUE(std::isnan(o.cn0_dbhz));
}

void expect_config_error(const std::string& json, const std::string& needle) {
  test::TempDir dir;
  const auto path = dir / "model.json";
  std::ofstream(path) << json;
  try {
    sim::read_signal_model(path);
    FAIL() << "accepted " << json;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(SignalModel, BadConfigsAreClearErrors) {
  expect_config_error(R"({"cn0_noise_sigma_db": -1})", "cn0_noise_sigma_db = -1 must be >= 0");
  expect_config_error(R"({"position_sigma_open_m": -2.5})", "position_sigma_open_m");
  expect_config_error(R"({"nlos_probability": 1.5})",
                      "nlos_probability = 1.5 must be within [0, 1]");
  expect_config_error(R"({"nlos_probability": -0.1})", "nlos_probability");
  expect_config_error(R"({"cn0_noise_sigma": 2})", "unknown key \"cn0_noise_sigma\"");
  expect_config_error(R"({"nlos_loss_db": "ten"})", "\"nlos_loss_db\" must be a number");
  expect_config_error(R"({"nlos_loss_db": 10,)", "not valid JSON");
  expect_config_error(R"([1, 2])", "must be a JSON object");
}

TEST(SignalModel, ConfigOverlaysTheDefaults) {
  test::TempDir dir;
  const auto path = dir / "model.json";
  std::ofstream(path) << R"({"nlos_probability": 0.25, "cn0_floor_dbhz": 15})";
  const sim::SignalModel m = sim::read_signal_model(path);
  EXPECT_EQ(m.nlos_probability, 0.25);
  EXPECT_EQ(m.cn0_floor_dbhz, 15);
  EXPECT_EQ(m.cn0_los_zenith_dbhz, sim::SignalModel{}.cn0_los_zenith_dbhz);
}

TEST(SkyTable, InterpolatedDirectionsMatchTheOrbits) {
  const gnss::Vec3 site = gnss::ecef_from_geodetic({57.7, 11.97, 20});
  const gnss::SkyTable sky(orbits(), site, start_time(), start_time() + 600, 30);
  std::vector<gnss::SkyDirection> dirs;
  const gnss::GpsSeconds t = start_time() + 317.25;  // between nodes
  sky.directions_at(t, 5.0, dirs);
  ASSERT_GE(dirs.size(), 15u);
  for (const gnss::SkyDirection& d : dirs) {
    const auto p = gnss::position_seen_from(orbits(), sky.satellites()[d.satellite], t, site);
    ASSERT_TRUE(p);
    const gnss::AzEl direct = gnss::azimuth_elevation(site, *p);
    EXPECT_NEAR(d.el_deg, direct.el_deg, 1e-3) << sky.satellites()[d.satellite].str();
    EXPECT_NEAR(std::remainder(d.az_deg - direct.az_deg, 360.0) * std::cos(deg_to_rad(d.el_deg)),
                0.0, 1e-3)
        << sky.satellites()[d.satellite].str();
    EXPECT_GE(d.el_deg, 5.0);
  }
}

TEST(Receivers, BoxesParseStrictly) {
  const sim::Box b = sim::parse_box("147750, 6398600,147900,6398750.5", "--box");
  EXPECT_EQ(b.xmin, 147750);
  EXPECT_EQ(b.ymax, 6398750.5);
  for (const char* bad : {"1,2,3", "1,2,3,4,5", "5,2,1,4", "1,2,3,x", "1,2,3,4x", ""})
    EXPECT_THROW(sim::parse_box(bad, "--box"), Error) << bad;
}

TEST(Receivers, WalkPausesAtEachWaypointAndLoops) {
  const std::vector<raster::WorldPoint> pts{{"a", 0, 0}, {"b", 10, 0}};
  // Pause 20 s at a, walk 10 m at 1 m/s, pause 20 s at b, walk back: a 60 s loop.
  const auto plan = sim::walking_receiver(pts, {0, 130, 1}, 1.0, 20.0);
  ASSERT_EQ(plan.epochs.size(), 131u);
  EXPECT_EQ(plan.epochs[19].x, 0);
  EXPECT_DOUBLE_EQ(plan.epochs[25].x, 5);
  EXPECT_EQ(plan.epochs[30].x, 10);
  EXPECT_EQ(plan.epochs[49].x, 10);
  EXPECT_DOUBLE_EQ(plan.epochs[55].x, 5);
  EXPECT_EQ(plan.epochs[60].x, 0);  // back at a: the loop restarts
  EXPECT_DOUBLE_EQ(plan.epochs[85].x, 5);
  EXPECT_EQ(plan.epochs[130].step, 130u);
}

TEST(Receivers, RandomReceiversAreUniformInTheBoxAndTimeAndRedrawnWhenRefused) {
  const sim::Box box{100, 200, 110, 220};
  const auto plan =
      sim::random_receivers(20000, box, {0, 1000, 0}, 7, [](double x, double) { return x >= 105; });
  ASSERT_EQ(plan.epochs.size(), 20000u);
  double mean_x = 0, mean_t = 0;
  for (std::size_t i = 0; i < plan.epochs.size(); ++i) {
    const auto& e = plan.epochs[i];
    EXPECT_GE(e.x, 105);
    EXPECT_LT(e.x, 110);
    EXPECT_GE(e.y, 200);
    EXPECT_LT(e.y, 220);
    if (i > 0) {
      EXPECT_GE(e.time, plan.epochs[i - 1].time);
    }
    mean_x += e.x / 20000, mean_t += e.time / 20000;
  }
  EXPECT_NEAR(mean_x, 107.5, 0.05);  // sd of the mean 1.44 / sqrt(20000) = 0.01
  EXPECT_NEAR(mean_t, 500, 6);       // 289 / 141 = 2
  const auto again =
      sim::random_receivers(20000, box, {0, 1000, 0}, 7, [](double x, double) { return x >= 105; });
  EXPECT_EQ(again.epochs[123].x, plan.epochs[123].x);
}

TEST(Simulate, AReceiverInTheOpenGetsEverySatelliteLos) {
  test::TempDir dir;
  test::write_test_geotiff(dir / "flat.tif", test::flat_dsm(200, 200, 10.0f));
  const auto dsm = raster::RasterSource::open(dir / "flat.tif", raster::GridCheck::metric_north_up);
  const auto& g = dsm.georef();
  const std::vector<raster::WorldPoint> pts{
      {"open", g.transform.col_centre_x(100), g.transform.row_centre_y(100)}};
  const auto plan = sim::static_receivers(pts, {start_time(), start_time() + 59, 1});
  sim::SimulationSettings s;
  s.sem.observer_height_m = 1.5;
  s.model = noiseless();
  const auto rows = run(dsm, plan, s, 60);
  ASSERT_GT(rows.size(), 60u * 15);
  const gnss::EcefToDsm frame(dsm);
  const gnss::Vec3 truth = frame.to_ecef(pts[0].x, pts[0].y, 11.5);
  for (const auto& r : rows) {
    ASSERT_EQ(r.state, sim::SignalState::los) << r.obs.sat.str() << " el " << r.obs.el_deg;
    EXPECT_GE(r.obs.el_deg, 5.0);
    EXPECT_NEAR(r.obs.cn0_dbhz, 25.2 + 14.5 * std::sin(deg_to_rad(r.obs.el_deg)), 1e-9);
    EXPECT_LT((r.truth - truth).norm(), 1e-6);
    EXPECT_LT((r.obs.receiver - truth).norm(), 1e-6);  // zero position sigma
  }
}

TEST(Simulate, AReceiverBesideAWallLosesTheSatellitesBehindItWhereTheSemSays) {
  test::TempDir dir;
  raster::Raster<float> r = test::flat_dsm(120, 120, 0.0f);
  for (std::int64_t col = 0; col < 120; ++col)  // an east-west wall, 30 m high, rows 50..52
    for (std::int64_t row = 50; row <= 52; ++row) r.at(row, col) = 30.0f;
  test::write_test_geotiff(dir / "wall.tif", r);
  const auto dsm = raster::RasterSource::open(dir / "wall.tif", raster::GridCheck::metric_north_up);
  const auto& g = dsm.georef();
  // 5 m south of the wall's south face, mid-length.
  const raster::WorldPoint p{"beside", g.transform.col_centre_x(60), g.transform.row_centre_y(57)};
  const auto plan = sim::static_receivers(std::span(&p, 1), {start_time(), start_time() + 299, 1});
  sim::SimulationSettings s;
  s.sem.observer_height_m = 1.5;
  s.model = noiseless();
  const auto rows = run(dsm, plan, s, 300);
  const auto backend = kernels::make_cpu_backend();
  const auto mask = raster::sem_at_points(dsm, std::span(&p, 1), s.sem, *backend).front();
  const double convergence = gnss::dsm_grid_convergence_deg(dsm);
  std::map<sim::SignalState, int> seen;
  for (const auto& row : rows) {
    const int a = s.sem.nearest_azimuth(row.obs.az_deg - convergence);
    const double m = mask.elevation_deg[a];
    ASSERT_EQ(row.mask_deg, mask.elevation_deg[a]);
    const sim::SignalState expected = row.obs.el_deg > m          ? sim::SignalState::los
                                      : m - row.obs.el_deg <= 5.0 ? sim::SignalState::diffracted
                                                                  : row.state;
    EXPECT_EQ(row.state, expected) << row.obs.sat.str() << " az " << row.obs.az_deg;
    if (m - row.obs.el_deg > 5.0) {
      EXPECT_TRUE(row.state == sim::SignalState::nlos || row.state == sim::SignalState::blocked);
    }
    // Satellites to the north below the wall's angle (atan(28.5 / 5) = 80 deg at az 0) are
    // behind it; those to the south are open.
    if (std::cos(deg_to_rad(row.obs.az_deg)) < -0.2) {
      EXPECT_EQ(row.state, sim::SignalState::los);
    }
    if (std::cos(deg_to_rad(row.obs.az_deg)) > 0.5 && row.obs.el_deg < 50) {
      EXPECT_NE(row.state, sim::SignalState::los) << row.obs.sat.str();
    }
    ++seen[row.state];
  }
  EXPECT_GT(seen[sim::SignalState::los], 0);
  EXPECT_GT(seen[sim::SignalState::nlos] + seen[sim::SignalState::blocked], 0);
}

std::string simulate_csv(const raster::RasterSource& dsm, const sim::ReceiverPlan& plan,
                         std::uint64_t seed, int threads, kernels::Backend* on = nullptr) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  sim::SimulationSettings s;
  s.seed = seed;
  s.sem.observer_height_m = 1.5;
  s.model.position_correlation_s = 30;
  const gnss::SkyTable sky = sky_for(dsm, 3600);
  const auto cpu = kernels::make_cpu_backend();
  std::ostringstream out;
  sim::write_simulated_csv_header(out);
  sim::simulate(dsm, sky, plan, s, on ? *on : *cpu,
                [&](std::span<const sim::SimulatedObservation> r) {
                  sim::write_simulated_csv_rows(out, r, plan);
                });
  return out.str();
}

TEST(Simulate, TheSameSeedGivesByteIdenticalOutputAtAnyThreadCount) {
  const auto dsm = raster::RasterSource::open(test::data_dir() / "gothenburg/DSM_KRbig.tif",
                                              raster::GridCheck::metric_north_up);
  const sim::Box box{147750, 6398600, 147900, 6398750};
  const auto plan = sim::random_receivers(3000, box, {start_time(), start_time() + 3600, 0}, 5,
                                          [](double, double) { return true; });
  const std::string one = simulate_csv(dsm, plan, 42, 1);
  const std::string two = simulate_csv(dsm, plan, 42, 2);
  EXPECT_GT(one.size(), 100000u);
  EXPECT_EQ(one, two);
  EXPECT_NE(one, simulate_csv(dsm, plan, 43, 2));
  // Static receivers with a correlated position error too.
  const std::vector<raster::WorldPoint> pts{{"a", 147830, 6398690}, {"b", 147800, 6398650}};
  const auto statics = sim::static_receivers(pts, {start_time(), start_time() + 600, 1});
  EXPECT_EQ(simulate_csv(dsm, statics, 9, 1), simulate_csv(dsm, statics, 9, 2));
}

TEST(Simulate, VulkanGivesTheSameBytes) {
  std::unique_ptr<kernels::Backend> vulkan;
  UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, "vulkan");
  const auto dsm = raster::RasterSource::open(test::data_dir() / "gothenburg/DSM_KRbig.tif",
                                              raster::GridCheck::metric_north_up);
  const auto plan = sim::random_receivers(300, {147750, 6398600, 147900, 6398750},
                                          {start_time(), start_time() + 3600, 0}, 5,
                                          [](double, double) { return true; });
  EXPECT_EQ(simulate_csv(dsm, plan, 42, 2), simulate_csv(dsm, plan, 42, 2, vulkan.get()));
}

TEST(Simulate, ReportedPositionsScatterWithTheConfiguredSigma) {
  test::TempDir dir;
  test::write_test_geotiff(dir / "flat.tif", test::flat_dsm(100, 100, 0.0f));
  const auto dsm = raster::RasterSource::open(dir / "flat.tif", raster::GridCheck::metric_north_up);
  const auto plan = sim::random_receivers(4000, {150010, 6399910, 150090, 6399990},
                                          {start_time(), start_time() + 600, 0}, 3,
                                          [](double, double) { return true; });
  sim::SimulationSettings s;
  s.model.position_sigma_open_m = s.model.position_sigma_canyon_m = 4.0;
  const auto rows = run(dsm, plan, s, 600);
  double sum2 = 0;
  std::size_t n = 0;
  gnss::Vec3 last = gnss::Vec3::Zero();
  for (const auto& r : rows) {
    if (r.truth == last) continue;  // one error per epoch
    last = r.truth;
    sum2 += (r.obs.receiver - r.truth).squaredNorm();
    ++n;
  }
  ASSERT_EQ(n, 4000u);
  EXPECT_NEAR(std::sqrt(sum2 / n / 2), 4.0, 0.15);  // horizontal only: two axes
}

TEST(Simulate, ReceiversOffTheDsmAreRefusedByName) {
  test::TempDir dir;
  test::write_test_geotiff(dir / "flat.tif", test::flat_dsm(50, 50, 0.0f));
  const auto dsm = raster::RasterSource::open(dir / "flat.tif", raster::GridCheck::metric_north_up);
  const std::vector<raster::WorldPoint> pts{{"far", 0, 0}};
  const auto plan = sim::static_receivers(pts, {start_time(), start_time() + 10, 1});
  try {
    run(dsm, plan, {}, 10);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("receiver far"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace umbra

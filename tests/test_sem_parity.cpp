// Vulkan against the CPU backend: the same masks bit for bit (the shader shares the CPU's
// float maths and the host converts tangents for both), on synthetic cities and the bundled
// real DSMs, through batching and device-memory limits. Skipped where Vulkan cannot run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/error.hpp"
#include "kernels/backend.hpp"
#include "raster/gdal_io.hpp"
#include "raster/sem_bulk.hpp"
#include "raster/synthetic_city.hpp"
#include "tests/sem_test_util.hpp"
#include "tests/test_backends.hpp"
#include "tests/test_support.hpp"
#ifdef UMBRA_HAVE_VULKAN
#include "kernels/vulkan/gpu.hpp"
#include "kernels/vulkan/vulkan_backend.hpp"
#endif

namespace umbra {
namespace {

using kernels::SemMethod;
using kernels::SemSettings;

struct FullRun {
  std::vector<float> elevation_deg;
  std::vector<std::uint8_t> edge_reached;
  std::vector<std::uint32_t> nodata_cells;
  std::vector<float> horizon_distance_m;
};

FullRun run_all_outputs(kernels::Backend& backend, const raster::Raster<float>& dsm,
                        const std::vector<CellIndex>& targets, const SemSettings& s, bool extras) {
  const std::size_t n = targets.size() * static_cast<std::size_t>(s.azimuth_count());
  FullRun run{std::vector<float>(n), std::vector<std::uint8_t>(n),
              std::vector<std::uint32_t>(extras ? n : 0), std::vector<float>(extras ? n : 0)};
  backend.get<kernels::SemKernel>().run(
      {dsm.view(), dsm.georef.transform.cell_width_m, dsm.georef.transform.cell_height_m}, targets,
      s, {run.elevation_deg, run.edge_reached, run.nodata_cells, run.horizon_distance_m});
  return run;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

void expect_identical(const FullRun& cpu, const FullRun& gpu) {
  ASSERT_EQ(cpu.elevation_deg.size(), gpu.elevation_deg.size());
  std::size_t differ = 0, first = 0;
  for (std::size_t i = 0; i < cpu.elevation_deg.size(); ++i) {
    const bool same = std::memcmp(&cpu.elevation_deg[i], &gpu.elevation_deg[i], sizeof(float)) == 0;
    if (!same && differ++ == 0) first = i;
  }
  EXPECT_EQ(differ, 0u) << "first at " << first << ": cpu " << cpu.elevation_deg[first]
                        << ", vulkan " << gpu.elevation_deg[first];
  EXPECT_EQ(cpu.edge_reached, gpu.edge_reached);
  EXPECT_EQ(cpu.nodata_cells, gpu.nodata_cells);
  EXPECT_TRUE(same_bits(cpu.horizon_distance_m, gpu.horizon_distance_m));
}

class SemParity : public ::testing::Test {
 protected:
  void SetUp() override { UMBRA_OPEN_BACKEND_OR_SKIP(vulkan, std::string("vulkan")); }
  std::unique_ptr<kernels::Backend> cpu = kernels::make_cpu_backend();
  std::unique_ptr<kernels::Backend> vulkan;
};

TEST_F(SemParity, SyntheticCitiesBitIdenticalForEverySetting) {
  struct Case {
    raster::SyntheticCity city;
    double step, max_distance, observer, cell_h_scale;
    SemMethod method;
    bool extras;
  };
  const Case cases[] = {
      {{160, 120, 1.0, 7, 0.0}, 3.0, INFINITY, 0.0, 1.0, SemMethod::naive, true},
      {{160, 120, 1.0, 7, 0.0}, 1.0, INFINITY, 1.7, 1.0, SemMethod::pyramid, false},
      {{200, 90, 0.5, 11, 0.15}, 7.5, 35.0, 1.5, 1.0, SemMethod::pyramid, true},
      {{130, 170, 2.0, 3, 0.1}, 2.0, INFINITY, 0.0, 1.5, SemMethod::pyramid, false},
      {{97, 61, 1.0, 5, 0.3}, 0.5, 40.0, -2.0, 0.8, SemMethod::naive, false},
  };
  for (const Case& c : cases) {
    raster::Raster<float> dsm = raster::synthetic_city(c.city);
    dsm.georef.transform.cell_height_m = c.city.cell_m * c.cell_h_scale;  // non-square cells too
    SemSettings s;
    s.azimuth_step_deg = c.step;
    s.max_distance_m = c.max_distance;
    s.observer_height_m = c.observer;
    s.method = c.method;
    s.pyramid_min_ray = 0;  // the pyramid on these small grids too
    const auto targets = test::all_cells(dsm.width(), dsm.height());
    SCOPED_TRACE(::testing::Message() << "seed " << c.city.seed << " step " << c.step << " "
                                      << kernels::to_string(c.method));
    expect_identical(run_all_outputs(*cpu, dsm, targets, s, c.extras),
                     run_all_outputs(*vulkan, dsm, targets, s, c.extras));
  }
}

raster::RasterSource open_bundled(const std::string& relative) {
  return raster::RasterSource::open(test::data_dir() / relative,
                                    raster::GridCheck::metric_north_up);
}

// Quantised cubes byte for byte through the whole bulk pipeline (tiles, halos, batches).
void expect_identical_cubes(kernels::Backend& cpu, kernels::Backend& vulkan,
                            const std::string& dsm_path, const SemSettings& s) {
  test::TempDir dir;
  const auto dsm = open_bundled(dsm_path);
  raster::BulkOutputs out;
  out.cube = dir / "cpu.tif";
  raster::run_bulk_sem(dsm, raster::TargetMask::all(), s, out, cpu);
  out.cube = dir / "vulkan.tif";
  raster::run_bulk_sem(dsm, raster::TargetMask::all(), s, out, vulkan);
  const auto a = raster::RasterSource::open(dir / "cpu.tif", raster::GridCheck::any);
  const auto b = raster::RasterSource::open(dir / "vulkan.tif", raster::GridCheck::any);
  ASSERT_EQ(a.band_count(), s.azimuth_count());
  // Raw uint8 codes as floats, every band of every cell.
  const auto values_a = a.read_window_all_bands(0, 0, a.georef().width, a.georef().height);
  const auto values_b = b.read_window_all_bands(0, 0, b.georef().width, b.georef().height);
  ASSERT_EQ(values_a.size(), values_b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < values_a.size(); ++i) differ += values_a[i] != values_b[i];
  EXPECT_EQ(differ, 0u) << dsm_path << ": " << differ << " of " << values_a.size() << " differ";
}

TEST_F(SemParity, GothenburgCubeAt360AzimuthsByteIdentical) {
  SemSettings s;  // the demo's settings: 1 degree, to the DSM edge
  expect_identical_cubes(*cpu, *vulkan, "gothenburg/DSM_KRbig.tif", s);
}

TEST_F(SemParity, AthensWithNodataAndTilesByteIdentical) {
  SemSettings s;
  s.azimuth_step_deg = 5.0;
  s.max_distance_m = 150.0;
  s.observer_height_m = 1.7;
  expect_identical_cubes(*cpu, *vulkan, "athens/DSM.tif", s);
}

TEST_F(SemParity, BilbaoWithThePyramidByteIdentical) {
  SemSettings s;  // 1359-cell rays: both backends bound chunks with the max pyramid
  s.azimuth_step_deg = 45.0;
  expect_identical_cubes(*cpu, *vulkan, "bilbao/BDSM.tif", s);
}

#ifdef UMBRA_HAVE_VULKAN
kernels::BackendOptions small_budget() {
  kernels::BackendOptions o;
  o.name = "vulkan";
  o.gpu_memory = 16ull << 20;
  return o;
}

TEST_F(SemParity, SmallMemoryBudgetRunsInBatchesWithTheSameResult) {
  // 16 MiB and 90 azimuths: about 40 000 targets per batch, so 200 x 300 cells take two.
  const auto dsm = raster::synthetic_city({200, 300, 1.0, 21, 0.05});
  SemSettings s;
  s.azimuth_step_deg = 4.0;
  const auto targets = test::all_cells(dsm.width(), dsm.height());
  auto limited = kernels::make_vulkan_backend(small_budget(), nullptr);
  expect_identical(run_all_outputs(*cpu, dsm, targets, s, false),
                   run_all_outputs(*limited, dsm, targets, s, false));
}

TEST_F(SemParity, GridOverTheBudgetIsRefusedOrFallsBackToTheCpu) {
  const auto dsm = test::flat_dsm(2200, 2100, 5.0f);  // 17.6 MiB of heights
  SemSettings s;
  s.azimuth_step_deg = 90.0;
  s.max_distance_m = 3.0;
  const std::vector<CellIndex> targets = {{0, 0}, {1000, 1000}};
  auto strict = kernels::make_vulkan_backend(small_budget(), nullptr);
  try {
    run_all_outputs(*strict, dsm, targets, s, false);
    FAIL() << "expected the budget to be refused";
  } catch (const kernels::gpu::Unavailable& e) {
    EXPECT_NE(std::string(e.what()).find("--gpu-memory"), std::string::npos) << e.what();
  }
  auto with_fallback = kernels::make_vulkan_backend(small_budget(), kernels::make_cpu_backend());
  const FullRun fell_back = run_all_outputs(*with_fallback, dsm, targets, s, false);
  EXPECT_EQ(with_fallback->name(), "cpu");
  expect_identical(run_all_outputs(*cpu, dsm, targets, s, false), fell_back);
  EXPECT_EQ(fell_back.elevation_deg[1], 0.0f);  // (0, 0) looking east over the flat grid
}

TEST_F(SemParity, SweepIsRefusedOnVulkan) {
  const auto dsm = test::flat_dsm(20, 20, 5.0f);
  SemSettings s;
  s.method = SemMethod::sweep;
  EXPECT_THROW(run_all_outputs(*vulkan, dsm, {{5, 5}}, s, false), Error);
}
#endif

}  // namespace
}  // namespace umbra

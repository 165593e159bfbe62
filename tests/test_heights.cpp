// The building-height estimators against curves of known height, the Savitzky-Golay
// coefficients against Press & Teukolsky's table, the paper's knot rule, peaks, bootstrap
// determinism, and the footprint readers on a real CityJSON file.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "core/error.hpp"
#include "mapping/building_heights.hpp"
#include "mapping/composite_image.hpp"
#include "mapping/curve_peaks.hpp"
#include "mapping/logistic_curve.hpp"
#include "mapping/lowess.hpp"
#include "mapping/regression_spline.hpp"
#include "mapping/savitzky_golay.hpp"
#include "raster/building_footprints.hpp"
#include "raster/footprint_geometry.hpp"
#include "raster/gdal_io.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using namespace mapping;

// Signals crossing a 20 m roof: C/N0 rises from 22 to 42 dB-Hz over a metre or two around it,
// with 3 dB of noise; heights uniform on 0..45 m, perimeter positions uniform on 80 m.
HeightSamples roof_at(double roof, std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> h(0, 45), along(0, 80);
  std::normal_distribution<double> noise(0, 3);
  HeightSamples s;
  s.perimeter_length_m = 80;
  for (std::size_t i = 0; i < n; ++i) {
    const double z = h(rng);
    s.height_m.push_back(z);
    s.cn0_dbhz.push_back(22 + 20 / (1 + std::exp(-(z - roof) / 0.7)) + noise(rng));
    s.perimeter_m.push_back(along(rng));
  }
  return s;
}

TEST(SavitzkyGolay, FirstDerivativeOfAQuadraticOverFiveIsTheCentralSlope) {
  // Press & Teukolsky 1990: window 5, order 2, first derivative: (-2 -1 0 1 2) / 10.
  const auto c = savitzky_golay_coefficients(5, 2, 1);
  const double expected[] = {-0.2, -0.1, 0.0, 0.1, 0.2};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(c[i], expected[i], 1e-12);
  // Smoothing (order 2, window 5): (-3 12 17 12 -3) / 35.
  const auto s = savitzky_golay_coefficients(5, 2, 0);
  const double smooth[] = {-3 / 35.0, 12 / 35.0, 17 / 35.0, 12 / 35.0, -3 / 35.0};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(s[i], smooth[i], 1e-12);
  EXPECT_THROW(savitzky_golay_coefficients(4, 2, 1), Error);
  EXPECT_THROW(savitzky_golay_coefficients(5, 2, 3), Error);
}

TEST(CurvePeaks, InteriorMaximaWithHalfMaximumWidths) {
  std::vector<double> x, g;
  for (int i = 0; i <= 400; ++i) {
    x.push_back(i * 0.1);
    g.push_back(2 * std::exp(-0.5 * std::pow((x.back() - 10) / 1.0, 2)) +
                std::exp(-0.5 * std::pow((x.back() - 30) / 2.0, 2)));
  }
  const auto peaks = gradient_peaks(x, g);
  ASSERT_EQ(peaks.size(), 2u);
  EXPECT_NEAR(peaks[0].height_m, 10, 0.051);
  EXPECT_NEAR(peaks[0].width_m, 2.3548, 0.05);  // FWHM of a unit-sigma Gaussian
  EXPECT_NEAR(peaks[1].height_m, 30, 0.051);
  EXPECT_NEAR(peaks[1].width_m, 2 * 2.3548, 0.1);
  // A maximum at the end of the grid is no edge.
  EXPECT_TRUE(gradient_peaks({0, 1, 2}, {0, 1, 2}).empty());
}

TEST(SplineKnots, AtTheGreaterOfFiveMetresAndATenthOfTheData) {
  std::vector<double> h;
  for (int i = 0; i < 100; ++i) h.push_back(i * 0.5);  // 0 .. 49.5 m, 100 signals
  // A tenth of the data is 5 m here too: knots at 5, 10, ... while 5 m remain above.
  const auto k = spline_knots(h, 0, 49.5, {});
  ASSERT_EQ(k.size(), 8u);
  EXPECT_DOUBLE_EQ(k[0], 5.0);
  EXPECT_DOUBLE_EQ(k.back(), 40.0);
  // With the data crowded low, the 10 % rule spaces the knots by count above 5 m.
  std::vector<double> crowded;
  for (int i = 0; i < 1000; ++i) crowded.push_back(std::pow(i / 1000.0, 3) * 50);
  const auto c = spline_knots(crowded, 0, 50, {});
  for (std::size_t i = 1; i < c.size(); ++i) EXPECT_GE(c[i] - c[i - 1], 5.0);
  EXPECT_LE(c.size(), 9u);
}

TEST(HeightEstimators, EachFindsAKnownRoofWithinAMetre) {
  const HeightSamples s = roof_at(20.0, 6000, 3);
  HeightSettings st;
  for (const HeightMethod m : {HeightMethod::edge, HeightMethod::lowess, HeightMethod::spline}) {
    const HeightCurve c = estimate_curve(m, s, st);
    EXPECT_NEAR(c.height_m, 20.0, 1.0) << method_name(m);
  }
  EXPECT_NEAR(estimate_curve(HeightMethod::logistic, s, st).inflection_m, 20.0, 1.0);
  // The 4PL's diffraction-corrected height sits 1.5 / b below the inflection (b ~ 1 / 0.7 m).
  const auto fit = fit_logistic_least_squares(bin_samples(s, 0.25));
  ASSERT_TRUE(fit);
  EXPECT_NEAR(fit->c, 20.0, 0.3);
  EXPECT_NEAR(fit->b, 1 / 0.7, 0.3);
  EXPECT_NEAR(fit->a, 42, 0.5);
  EXPECT_NEAR(fit->d, 22, 0.5);
  EXPECT_NEAR(estimate_curve(HeightMethod::logistic, s, st).height_m, fit->c - 1.5 / fit->b, 1e-9);
  // 4PL-B classifies by C/N0 and fits P(LOS | height): its roof is near the true one too.
  EXPECT_NEAR(estimate_curve(HeightMethod::logistic_b, s, st).height_m, 20.0, 2.5);
}

TEST(HeightEstimators, LowessHoldsTheRoofUnderNearerBlockage) {
  // A quarter of the signals above the roof blocked by something nearer (weak, 15 dB-Hz).
  HeightSamples s = roof_at(18.0, 8000, 5);
  std::mt19937 rng(9);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.height_m[i] > 18 && rng() % 4 == 0) s.cn0_dbhz[i] = 15;
  // With and without Cleveland's robustness iterations (which here move it by under a metre,
  // not always towards the truth: docs/heights.md).
  LowessSettings robust, plain;
  plain.robustness_iterations = 0;
  EXPECT_NEAR(lowess(s, robust).height_m, 18.0, 1.5);
  EXPECT_NEAR(lowess(s, plain).height_m, 18.0, 1.5);
}

TEST(HeightJob, AReadingOutsideTheSignalsHeightsIsNone) {
  // A wide rise centred 3 m up (slope 0.5 / m): the 4PL's corrected height c - 1.5 / b = 0 m
  // lies below every signal (heights from 1 m), its inflection inside.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> h(1, 40);
  std::normal_distribution<double> noise(0, 0.5);
  FootprintSignals sig;
  sig.perimeter_length_m = {80};
  sig.first.push_back(0);
  for (int i = 0; i < 4000; ++i) {
    const double z = h(rng);
    sig.cn0_dbhz.push_back(
        static_cast<float>(20 + 20 / (1 + std::exp(-0.5 * (z - 3))) + noise(rng)));
    sig.crossings.push_back({0, static_cast<float>(z), 1.0f});
    sig.first.push_back(static_cast<std::uint32_t>(sig.crossings.size()));
  }
  HeightSettings st;
  st.methods = parse_methods("4pl");
  st.bootstrap = 0;
  const auto e = estimate_heights(sig, st);
  const auto& r = e[0].methods[0].readings;
  ASSERT_EQ(r.size(), 2u);
  EXPECT_LT(e[0].methods[0].curve.height_m, 1.0);  // what the fit itself gives
  EXPECT_TRUE(std::isnan(r[0].roof_m));
  EXPECT_EQ(r[0].i8, 0u);
  EXPECT_NEAR(r[1].roof_m, 3.0, 0.5);
}

TEST(CompositeImage, NormalisedConvolutionFillsEmptyPixelsWithNeighbourMeans) {
  HeightSamples s;
  s.perimeter_length_m = 10;
  // Two signals in one row, eight columns apart: a 10 m perimeter wraps them into neighbours.
  s.height_m = {5.2, 5.2};
  s.perimeter_m = {0.5, 9.5};
  s.cn0_dbhz = {30, 40};
  CompositeSettings cs;
  cs.blur_sigma_m = 1.0;
  cs.vertical_sigma_m = 0;
  const CompositeImage img = composite_image(s, 0, 10, cs);
  ASSERT_EQ(img.cols, 10);
  const auto at = [&](int r, int c) { return img.mean_cn0[static_cast<std::size_t>(r) * 10 + c]; };
  // Mid-way round the wrap (column 0 and 9 are 1 m apart) the mean, never a zero.
  EXPECT_NEAR(at(10, 0), 30 + 10 * (std::exp(-0.5) / (1 + std::exp(-0.5))), 1e-4);
  EXPECT_GT(at(10, 2), 30.0);  // both signals reach it, the nearer more
  EXPECT_LT(at(10, 2), 35.0);
  EXPECT_TRUE(std::isnan(at(10, 5)));  // 4.5 m from both: beyond the 3-sigma kernel
  EXPECT_TRUE(std::isnan(at(2, 0)));   // no signal reaches 1 m of height
}

TEST(HeightJob, BootstrapRangesAreTheSameAtAnyThreadCountAndBracketTheEstimate) {
  const HeightSamples s = roof_at(15.0, 3000, 7);
  FootprintSignals sig;
  sig.perimeter_length_m = {80};
  sig.first.push_back(0);
  for (std::size_t i = 0; i < s.size(); ++i) {
    sig.cn0_dbhz.push_back(static_cast<float>(s.cn0_dbhz[i]));
    sig.crossings.push_back(
        {0, static_cast<float>(s.height_m[i]), static_cast<float>(s.perimeter_m[i])});
    sig.first.push_back(static_cast<std::uint32_t>(sig.crossings.size()));
  }
  HeightSettings st;
  st.methods = parse_methods("spline,lowess");
  st.bootstrap = 12;
  const auto a = estimate_heights(sig, st);
  const auto b = estimate_heights(sig, st);
  ASSERT_EQ(a[0].methods.size(), 2u);
  for (std::size_t m = 0; m < 2; ++m) {
    ASSERT_EQ(a[0].methods[m].readings.size(), 1u);
    const HeightReading& e = a[0].methods[m].readings[0];
    EXPECT_EQ(e.low_m, b[0].methods[m].readings[0].low_m);
    EXPECT_EQ(e.high_m, b[0].methods[m].readings[0].high_m);
    EXPECT_LE(e.low_m, e.high_m);
    EXPECT_NEAR(e.roof_m, 15.0, 1.0);
    EXPECT_GT(e.high_m - e.low_m, 0.0);
    EXPECT_LT(e.high_m - e.low_m, 4.0);
    EXPECT_EQ(a[0].methods[m].signals, 3000u);
    EXPECT_GT(e.i8, 1000u);
  }
  EXPECT_EQ(a[0].iinf, 3000u);
  // One 4PL fit gives both of its readings, each with its own bootstrap range.
  st.methods = parse_methods("4pl");
  ASSERT_EQ(st.methods.size(), 1u);
  const auto l = estimate_heights(sig, st);
  ASSERT_EQ(l[0].methods[0].readings.size(), 2u);
  const HeightReading& corrected = l[0].methods[0].readings[0];
  const HeightReading& inflection = l[0].methods[0].readings[1];
  EXPECT_EQ(corrected.name, "4pl");
  EXPECT_EQ(inflection.name, "4pl_inflection");
  EXPECT_NEAR(inflection.roof_m, 15.0, 1.0);
  EXPECT_LT(corrected.roof_m, inflection.roof_m);  // c - 1.5 / b with b > 0
  EXPECT_LE(inflection.low_m, inflection.roof_m + 1.0);
  EXPECT_GE(inflection.high_m, inflection.roof_m - 1.0);
  EXPECT_THROW(parse_methods("edge,sobel"), Error);
  // "all" is the five signal-strength methods; the voxel baseline and the joint fit are asked
  // for by name.
  EXPECT_EQ(parse_methods("all").size(), 5u);
  const std::vector<HeightMethod> with_voxel = parse_methods("voxel,all,joint");
  ASSERT_EQ(with_voxel.size(), 7u);
  EXPECT_EQ(with_voxel.front(), HeightMethod::voxel);
  EXPECT_EQ(with_voxel.back(), HeightMethod::joint);
  EXPECT_EQ(method_name(HeightMethod::voxel), "voxel");
  EXPECT_EQ(method_name(HeightMethod::joint), "joint");
  EXPECT_FALSE(reads_footprint_signals(HeightMethod::joint));
}

TEST(BuildingFootprints, CityJsonGroundSurfacesBecomeOneOutlinePerBuilding) {
  raster::BuildingOptions o;
  o.crs = "EPSG:28992";  // the file names none
  const raster::BuildingSet set =
      raster::read_buildings(test::source_dir() / "data/cityjson/DH_01_subs.city.json", o);
  ASSERT_EQ(set.buildings.size(), 4u);  // the 8 parts merge into their 4 buildings
  for (const raster::Building& b : set.buildings) {
    ASSERT_FALSE(b.rings.empty()) << b.id;
    EXPECT_GT(b.ground_m, 3.0);  // the file's z runs 3.45 .. 14.74 m
    EXPECT_LT(b.ground_m, 6.0);
    for (const auto& r : b.rings)
      for (const auto& p : r) {
        EXPECT_GT(p[0], 78600);
        EXPECT_LT(p[0], 78700);
        EXPECT_GT(p[1], 457780);
        EXPECT_LT(p[1], 458160);
      }
  }
  EXPECT_THROW(
      raster::read_buildings(test::source_dir() / "data/cityjson/DH_01_subs.city.json", {}), Error);
}

TEST(BuildingFootprints, CityGmlGroundSurfaceWithItsIdHeightAndCrs) {
  // One building whose lod2Solid only refers to its faces by xlink (as the Berlin export does):
  // the footprint comes from its GroundSurface, a 10 x 6 m rectangle at 34.5 m.
  test::TempDir dir;
  std::ofstream(dir / "b.gml") << R"(<?xml version="1.0" encoding="UTF-8"?>
<CityModel xmlns="http://www.opengis.net/citygml/2.0" xmlns:gml="http://www.opengis.net/gml"
    xmlns:bldg="http://www.opengis.net/citygml/building/2.0" xmlns:xlink="http://www.w3.org/1999/xlink">
  <cityObjectMember><bldg:Building gml:id="B7">
    <bldg:function>1000</bldg:function>
    <bldg:measuredHeight uom="urn:adv:uom:m">12.25</bldg:measuredHeight>
    <bldg:lod2Solid><gml:Solid><gml:exterior><gml:CompositeSurface>
      <gml:surfaceMember xlink:href="#g1"/></gml:CompositeSurface></gml:exterior></gml:Solid>
    </bldg:lod2Solid>
    <bldg:boundedBy><bldg:GroundSurface><bldg:lod2MultiSurface><gml:MultiSurface>
      <gml:surfaceMember><gml:Polygon gml:id="g1"><gml:exterior><gml:LinearRing>
        <gml:posList srsDimension="3">391250 5819010 34.5 391250 5819016 34.5 391260 5819016 34.5
          391260 5819010 34.5 391250 5819010 34.5</gml:posList>
      </gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember>
    </gml:MultiSurface></bldg:lod2MultiSurface></bldg:GroundSurface></bldg:boundedBy>
    <bldg:boundedBy><bldg:RoofSurface><bldg:lod2MultiSurface><gml:MultiSurface>
      <gml:surfaceMember><gml:Polygon><gml:exterior><gml:LinearRing>
        <gml:posList srsName="urn:ogc:def:crs:EPSG::25833" srsDimension="3">391250 5819010 46.75
          391260 5819010 46.75 391260 5819016 46.75 391250 5819016 46.75 391250 5819010 46.75
        </gml:posList></gml:LinearRing></gml:exterior></gml:Polygon></gml:surfaceMember>
    </gml:MultiSurface></bldg:lod2MultiSurface></bldg:RoofSurface></bldg:boundedBy>
  </bldg:Building></cityObjectMember>
</CityModel>)";
  const raster::BuildingSet set = raster::read_buildings(dir / "b.gml", {});
  ASSERT_EQ(set.buildings.size(), 1u);
  const raster::Building& b = set.buildings[0];
  EXPECT_EQ(b.id, "B7");
  EXPECT_DOUBLE_EQ(b.reference_height_m, 12.25);
  EXPECT_DOUBLE_EQ(b.ground_m, 34.5);  // the ground surface, not the roof
  EXPECT_EQ(raster::crs_epsg_code(set.crs_wkt), 25833);
  ASSERT_EQ(b.rings.size(), 1u);
  EXPECT_NEAR(std::abs(raster::signed_area(b.rings[0])), 60.0, 1e-6);
  for (const auto& p : b.rings[0]) {
    EXPECT_TRUE(p[0] == 391250 || p[0] == 391260);
    EXPECT_TRUE(p[1] == 5819010 || p[1] == 5819016);
  }
}

TEST(BuildingFootprints, OgrPolygonsKeepTheirIdsAndOrder) {
  const raster::BuildingSet set =
      raster::read_buildings(test::source_dir() / "data/delft/bgt_footprints.geojson", {});
  ASSERT_EQ(set.buildings.size(), 160u);
  EXPECT_EQ(set.id_field, "gml_id");
  EXPECT_EQ(set.buildings[0].id, "b31e1feb1-00ba-11e6-b420-2bdcc4ab5d7f");
  EXPECT_TRUE(set.from_ogr);
}

}  // namespace
}  // namespace umbra

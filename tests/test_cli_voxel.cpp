// `umbra voxel` end to end through the shipped binary: the octomap mode's .ot against
// liboctomap's own map of the same rays (bit for bit), the .bt's occupancy classes, incremental
// updates equal to one run over both inputs, footprint heights keeping every input field, and
// one-line refusals of bad input that leave no output behind.
#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <tuple>

#include "raster/gdal_io.hpp"
#include "tests/test_support.hpp"

namespace umbra {
namespace {

using Leaves = std::map<std::tuple<int, int, int>, float>;

// Every leaf of a tree, pruned nodes expanded to the finest voxels.
Leaves leaves_of(const octomap::OcTree& tree) {
  Leaves out;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const int side = 1 << (tree.getTreeDepth() - it.getDepth());
    const octomap::OcTreeKey k = it.getIndexKey();
    for (int dz = 0; dz < side; ++dz)
      for (int dy = 0; dy < side; ++dy)
        for (int dx = 0; dx < side; ++dx) out[{k[0] + dx, k[1] + dy, k[2] + dz}] = it->getLogOdds();
  }
  return out;
}

std::unique_ptr<octomap::OcTree> read_ot(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  auto* tree = dynamic_cast<octomap::OcTree*>(octomap::AbstractOcTree::read(in));
  return std::unique_ptr<octomap::OcTree>(tree);
}

std::uint32_t bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

struct CsvRay {
  std::array<float, 3> a, b;
  bool blocked;
};

// Receivers on the ground of a 200 x 200 x 100 m box towards random directions, inside it, every
// coordinate a multiple of 1/64 m (exact in float and in the CSV's decimal).
std::vector<CsvRay> csv_rays(int count, double blocked_share, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> xy(64 * 40, 64 * 160), len(64 * 10, 64 * 80);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<CsvRay> rays;
  for (int i = 0; i < count; ++i) {
    const float x = xy(rng) / 64.0f, y = xy(rng) / 64.0f, z = 1.5f;
    const float dx = (len(rng) - 64 * 45) / 64.0f, dy = (len(rng) - 64 * 45) / 64.0f,
                dz = len(rng) / 128.0f;
    rays.push_back({{x, y, z}, {x + dx, y + dy, z + dz}, u(rng) < blocked_share});
  }
  return rays;
}

void write_rays(const std::filesystem::path& path, const std::vector<CsvRay>& rays) {
  std::ofstream out(path);
  out.precision(10);  // every 1/64 m exactly
  out << "x0,y0,z0,x1,y1,z1,state\n";
  for (const CsvRay& r : rays)
    out << r.a[0] << ',' << r.a[1] << ',' << r.a[2] << ',' << r.b[0] << ',' << r.b[1] << ','
        << r.b[2] << ',' << (r.blocked ? "blocked" : "los") << '\n';
}

octomap::OcTree oracle(const std::vector<CsvRay>& rays) {
  octomap::OcTree tree(1.0);
  octomap::KeyRay keys;
  for (const CsvRay& r : rays) {
    tree.computeRayKeys(octomap::point3d(r.a[0], r.a[1], r.a[2]),
                        octomap::point3d(r.b[0], r.b[1], r.b[2]), keys);
    for (const octomap::OcTreeKey& k : keys) tree.updateNode(k, r.blocked);
  }
  return tree;
}

using test::file_bytes;
using test::files_under;

TEST(CliVoxel, OctomapModeOtIsLiboctomapsMapBitForBit) {
  test::TempDir dir;
  const std::vector<CsvRay> rays = csv_rays(5000, 0.0, 3);  // free rays only
  write_rays(dir / "rays.csv", rays);
  const auto r = test::run_umbra("voxel --rays " + (dir / "rays.csv").string() +
                                 " --bounds 0,0,0,200,200,100 --update octomap -o " +
                                 (dir / "map.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto ours = read_ot(dir / "map.ot");
  ASSERT_TRUE(ours);
  const Leaves a = leaves_of(*ours), b = leaves_of(oracle(rays));
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 10000u);
  std::size_t differ = 0;
  for (const auto& [k, v] : b) differ += !a.count(k) || bits(a.at(k)) != bits(v);
  EXPECT_EQ(differ, 0u);
}

// OctoMap's own tools open umbra's files: compare_octrees finds no difference between umbra's
// .ot and liboctomap's of the same free rays, and convert_octree reads umbra's .bt.
TEST(CliVoxel, OctomapToolsOpenUmbrasFiles) {
  if (!std::filesystem::exists("/usr/bin/compare_octrees"))
    GTEST_SKIP() << "octomap-tools is not installed (scripts/test.sh installs it)";
  test::TempDir dir;
  const std::vector<CsvRay> rays = csv_rays(2000, 0.0, 9);
  write_rays(dir / "rays.csv", rays);
  for (const char* name : {"ours.ot", "ours.bt"}) {
    const auto r =
        test::run_umbra("voxel --rays " + (dir / "rays.csv").string() +
                        " --bounds 0,0,0,200,200,100 --update octomap -o " + (dir / name).string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  octomap::OcTree theirs = oracle(rays);
  ASSERT_TRUE(theirs.write((dir / "theirs.ot").string()));
  const std::string log = (dir / "compare.log").string();
  ASSERT_EQ(std::system(("compare_octrees " + (dir / "ours.ot").string() + " " +
                         (dir / "theirs.ot").string() + " > " + log + " 2>&1")
                            .c_str()),
            0);
  const std::string out = file_bytes(log);
  EXPECT_NE(out.find("KLD: 0\n"), std::string::npos) << out;
  ASSERT_EQ(std::system(("convert_octree " + (dir / "ours.bt").string() + " " +
                         (dir / "back.ot").string() + " > " + log + " 2>&1")
                            .c_str()),
            0)
      << file_bytes(log);
  const auto back = read_ot(dir / "back.ot");
  ASSERT_TRUE(back);
  EXPECT_EQ(leaves_of(*back).size(), leaves_of(theirs).size());
}

TEST(CliVoxel, BtHoldsLiboctomapsOccupancyClasses) {
  test::TempDir dir;
  const std::vector<CsvRay> rays = csv_rays(3000, 0.3, 4);
  write_rays(dir / "rays.csv", rays);
  const auto r = test::run_umbra("voxel --rays " + (dir / "rays.csv").string() +
                                 " --bounds 0,0,0,200,200,100 --update octomap -o " +
                                 (dir / "map.bt").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  octomap::OcTree ours(1.0);
  ASSERT_TRUE(ours.readBinary((dir / "map.bt").string()));
  octomap::OcTree theirs = oracle(rays);
  const Leaves a = leaves_of(ours), b = leaves_of(theirs);
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0, occupied = 0;
  for (const auto& [k, v] : b) {
    differ += !a.count(k) || (a.at(k) >= 0) != (v >= 0);
    occupied += v >= 0;
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(occupied, 1000u);
  // The file OctoMap itself writes for its map (maximum likelihood, pruned), byte for byte, and
  // smaller than the same map's classes written node for node (writeBinaryConst, unpruned).
  ASSERT_TRUE(theirs.writeBinaryConst((dir / "unpruned.bt").string()));
  ASSERT_TRUE(theirs.writeBinary((dir / "theirs.bt").string()));
  const std::string ours_bytes = file_bytes(dir / "map.bt");
  EXPECT_TRUE(ours_bytes == file_bytes(dir / "theirs.bt"));
  EXPECT_LT(ours_bytes.size(), file_bytes(dir / "unpruned.bt").size());
}

TEST(CliVoxel, UpdatingAMapEqualsBuildingFromBothInputs) {
  test::TempDir dir;
  write_rays(dir / "a.csv", csv_rays(1500, 0.3, 7));
  write_rays(dir / "b.csv", csv_rays(1500, 0.3, 8));
  for (const std::string rule : {"octomap", "noisy-or"}) {
    const std::string common = " --bounds 0,0,0,200,200,100 --update " + rule;
    ASSERT_EQ(test::run_umbra("voxel --rays " + (dir / "a.csv").string() + common + " -o " +
                              (dir / "a.ot").string())
                  .exit_code,
              0);
    const auto inc =
        test::run_umbra("-q voxel --rays " + (dir / "b.csv").string() + common + " --update-map " +
                        (dir / "a.ot").string() + " -o " + (dir / "ab.ot").string());
    ASSERT_EQ(inc.exit_code, 0) << inc.err;
    // liboctomap's own reading chatter ("Reading octree type OcTree", "Done") stays out of -q.
    EXPECT_EQ(inc.err, "");
    ASSERT_EQ(
        test::run_umbra("voxel --rays " + (dir / "a.csv").string() + " " +
                        (dir / "b.csv").string() + common + " -o " + (dir / "both.ot").string())
            .exit_code,
        0);
    const std::string ab = file_bytes(dir / "ab.ot"), both = file_bytes(dir / "both.ot");
    EXPECT_GT(ab.size(), 1000u);
    EXPECT_TRUE(ab == both) << rule;
  }
  // A map cut short in its header or in its tree (which liboctomap alone reads as a smaller
  // tree): one error line naming it, no output.
  const std::string whole = file_bytes(dir / "a.ot");
  for (const std::size_t keep : {std::size_t{40}, whole.size() / 2}) {
    std::ofstream(dir / "cut.ot", std::ios::binary) << whole.substr(0, keep);
    const auto cut = test::run_umbra("voxel --rays " + (dir / "b.csv").string() +
                                     " --bounds 0,0,0,200,200,100 --update-map " +
                                     (dir / "cut.ot").string() + " -o " + (dir / "c.ot").string());
    EXPECT_NE(cut.exit_code, 0) << keep;
    EXPECT_NE(cut.err.find("cut.ot"), std::string::npos) << cut.err;
    EXPECT_EQ(std::count(cut.err.begin(), cut.err.end(), '\n'), 1) << cut.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "c.ot"));
  }
}

// umbra's own .uvx map: under --memory 16M (tiles paged to disk and back; noisy-or tile group by
// tile group) the same files as in memory; continued with --update-map the same as built from both;
// its .ot the same bytes as the .ot written directly; a damaged tile refused in one line naming it.
TEST(CliVoxel, UvxMapUnderAMemoryBudgetIsTheSameMap) {
  test::TempDir dir;
  write_rays(dir / "a.csv", csv_rays(800, 0.3, 17));
  write_rays(dir / "b.csv", csv_rays(800, 0.3, 18));
  write_rays(dir / "c.csv", csv_rays(800, 0.3, 19));
  const std::string inputs = " --rays " + (dir / "a.csv").string() + " --rays " +
                             (dir / "b.csv").string() + " --rays " + (dir / "c.csv").string();
  for (const std::string rule : {"octomap", "noisy-or"}) {
    const std::string common =
        " --bounds 0,0,0,200,200,100 --resolution 0.5 --origin auto --update " + rule;
    auto r = test::run_umbra("voxel" + inputs + common + " -o " + (dir / "mem.uvx").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    // The octomap rule's map above was built tile by tile (--order auto); this one in batches
    // of rays against the whole map, paged.
    r = test::run_umbra("voxel" + inputs + common + " --order rays --memory 16M --swap-dir " +
                        dir.path().string() + " --json -o " + (dir / "paged.uvx").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out.find("\"tiles_paged_out\": 0,"), std::string::npos) << r.out;
    // Noisy-or's batches reach more tiles than fit: built tile group by tile group, each
    // group twice a batch (its sums, then its deltas); the box holds 2 x 2 tiles.
    if (rule == "noisy-or") {
      const auto summary = nlohmann::json::parse(r.out);
      ASSERT_TRUE(summary.contains("most_tile_groups")) << r.out;
      const auto groups = summary.at("most_tile_groups").get<std::uint64_t>();
      EXPECT_GE(groups, 2u);
      EXPECT_LE(groups, 4u);
      EXPECT_GE(summary.at("tile_group_builds").get<std::uint64_t>(), 2 * groups);
    }
    const auto mem = files_under(dir / "mem.uvx");
    EXPECT_GT(mem.size(), 3u);  // the manifest and tiles
    EXPECT_TRUE(mem == files_under(dir / "paged.uvx")) << rule;
    // No swap directory is left behind.
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
      EXPECT_EQ(e.path().filename().string().find("umbra-voxel-swap"), std::string::npos);

    // Continuing the .uvx map of a and b with c gives the same map.
    r = test::run_umbra("voxel --rays " + (dir / "a.csv").string() + " --rays " +
                        (dir / "b.csv").string() + common + " -o " + (dir / "ab.uvx").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = test::run_umbra("voxel --rays " + (dir / "c.csv").string() + common +
                        " --memory 16M --update-map " + (dir / "ab.uvx").string() + " -o " +
                        (dir / "abc.uvx").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(mem == files_under(dir / "abc.uvx")) << rule;

    // Its .ot equals the .ot of a run in memory.
    r = test::run_umbra("voxel" + inputs + common + " -o " + (dir / "mem.ot").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = test::run_umbra("voxel --rays " + (dir / "c.csv").string() + common +
                        " --memory 16M --update-map " + (dir / "ab.uvx").string() + " -o " +
                        (dir / "abc.ot").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(file_bytes(dir / "mem.ot") == file_bytes(dir / "abc.ot")) << rule;
    for (const char* d : {"mem.uvx", "paged.uvx", "ab.uvx", "abc.uvx"})
      std::filesystem::remove_all(dir / d);
  }
  // A damaged tile: one line naming it, and no output (in batches, and tile by tile).
  for (const std::string rule : {"noisy-or", "octomap"}) {
    const std::string common = " --bounds 0,0,0,200,200,100 --origin auto --update " + rule;
    auto r = test::run_umbra("voxel --rays " + (dir / "a.csv").string() + common + " -o " +
                             (dir / "a.uvx").string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    std::filesystem::path tile;
    for (const auto& e : std::filesystem::directory_iterator(dir / "a.uvx" / "tiles"))
      tile = e.path();
    {
      std::fstream f(tile, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(200);
      f.put('\x55');
    }
    // Quiet: tile by tile, the map is opened lazily, and its "continuing" line comes first.
    r = test::run_umbra("-q voxel --rays " + (dir / "b.csv").string() + common + " --update-map " +
                        (dir / "a.uvx").string() + " -o " + (dir / "b.uvx").string());
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE(r.err.find(tile.filename().string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("checksum"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << rule << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir / "b.uvx")) << rule;
    std::filesystem::remove_all(dir / "a.uvx");
  }
  // Tile by tile is for the octomap rule and a .uvx map: said in one line, nothing written.
  auto r =
      test::run_umbra("voxel --rays " + (dir / "a.csv").string() +
                      " --bounds 0,0,0,200,200,100 --order tiles -o " + (dir / "n.uvx").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--order tiles"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "n.uvx"));
}

// --entropy: a band per voxel layer, each known voxel's entropy of its .ot log-odds, NaN for
// the unknown ones.
TEST(CliVoxel, EntropyRasterHoldsEveryVoxelsPosteriorEntropy) {
  test::TempDir dir;
  std::vector<CsvRay> rays;
  for (const CsvRay& r : csv_rays(300, 0.3, 31))  // shrunk into a 40 x 40 x 20 m box
    rays.push_back({{r.a[0] / 5, r.a[1] / 5, r.a[2]},
                    {r.a[0] / 5 + (r.b[0] - r.a[0]) / 8, r.a[1] / 5 + (r.b[1] - r.a[1]) / 8,
                     r.a[2] + (r.b[2] - r.a[2]) / 8},
                    r.blocked});
  write_rays(dir / "rays.csv", rays);
  const auto r = test::run_umbra("voxel --rays " + (dir / "rays.csv").string() +
                                 " --bounds 0,0,0,40,40,20 -o " + (dir / "m.ot").string() +
                                 " --entropy " + (dir / "e.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto tree = read_ot(dir / "m.ot");
  ASSERT_TRUE(tree);
  const Leaves leaves = leaves_of(*tree);
  const auto src = raster::RasterSource::open(dir / "e.tif", raster::GridCheck::any);
  ASSERT_EQ(src.band_count(), 20);
  ASSERT_EQ(src.georef().width, 40);
  ASSERT_EQ(src.georef().height, 40);
  std::size_t known = 0, checked = 0;
  for (int band = 1; band <= 20; ++band) {
    const auto layer = src.read_all(band);
    for (int row = 0; row < 40; ++row)
      for (int col = 0; col < 40; ++col) {
        const float e = layer.at(row, col);
        const auto it = leaves.find({32768 + col, 32768 + 39 - row, 32768 + band - 1});
        if (it == leaves.end()) {
          EXPECT_TRUE(std::isnan(e)) << row << " " << col << " " << band;
          continue;
        }
        const double p = 1 / (1 + std::exp(-static_cast<double>(it->second)));
        EXPECT_NEAR(e, -p * std::log2(p) - (1 - p) * std::log2(1 - p), 1e-6);
        ++known;
        checked += !std::isnan(e);
      }
  }
  EXPECT_EQ(known, leaves.size());
  EXPECT_EQ(checked, known);
  EXPECT_GT(known, 1000u);
}

TEST(CliVoxel, FootprintHeightsKeepEveryFieldAndAddTheEstimates) {
  test::TempDir dir;
  // A 20 x 20 x 20 m block at x, y 40..60; rays from the ground around it, blocked when they
  // cross it (hand-labelled geometry).
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  std::ofstream rays(dir / "rays.csv");
  rays << "x0,y0,z0,x1,y1,z1,state\n";
  for (int i = 0; i < 20000; ++i) {
    double x, y;
    do {
      x = 100 * u(rng);
      y = 100 * u(rng);
    } while (x > 38 && x < 62 && y > 38 && y < 62);
    const double az = 2 * M_PI * u(rng), el = (10 + 80 * u(rng)) * M_PI / 180;
    const double d[3] = {std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el)};
    double t0 = 0, t1 = 1e9;
    bool inside = true;
    const double lo[3] = {40, 40, 0}, hi[3] = {60, 60, 20}, p[3] = {x, y, 1.5};
    for (int k = 0; k < 3 && inside; ++k) {
      double a = (lo[k] - p[k]) / d[k], b = (hi[k] - p[k]) / d[k];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      inside = t1 > t0;
    }
    rays << x << ',' << y << ",1.5," << x + 300 * d[0] << ',' << y + 300 * d[1] << ','
         << 1.5 + 300 * d[2] << ',' << (inside ? "blocked" : "los") << '\n';
  }
  rays.close();
  std::ofstream(dir / "fp.geojson") << R"({"type":"FeatureCollection",
"crs":{"type":"name","properties":{"name":"urn:ogc:def:crs:EPSG::3007"}},"features":[
{"type":"Feature","properties":{"name":"block","storeys":6},"geometry":{"type":"Polygon","coordinates":[[[40,40],[60,40],[60,60],[40,60],[40,40]]]}},
{"type":"Feature","properties":{"name":"yard","storeys":0},"geometry":{"type":"Polygon","coordinates":[[[5,5],[25,5],[25,25],[5,25],[5,5]]]}}]})";
  const auto r = test::run_umbra(
      "voxel --rays " + (dir / "rays.csv").string() + " --bounds 0,0,0,100,100,40 --footprints " +
      (dir / "fp.geojson").string() + " --footprint-heights " + (dir / "out.geojson").string() +
      " --height-raster " + (dir / "h.tif").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string out = file_bytes(dir / "out.geojson");
  for (const char* field : {"\"name\": \"block\"", "\"storeys\": 6", "\"height_m\"",
                            "\"height_low_m\"", "\"height_high_m\"", "\"rays\""})
    EXPECT_NE(out.find(field), std::string::npos) << field << "\n" << out;
  // The block's height within 2 voxels above its 20 m roof, the yard on the floor.
  const auto height_of = [&](const std::string& name) {
    const std::size_t at = out.find("\"name\": \"" + name + "\"");
    const std::size_t h = out.find("\"height_m\": ", at);
    return std::stod(out.substr(h + 12));
  };
  EXPECT_GE(height_of("block"), 19.0);
  EXPECT_LE(height_of("block"), 23.0);
  EXPECT_LE(height_of("yard"), 1.0);

  // Tile by tile (the octomap rule into a .uvx map) the raster, the heights and the map are the
  // batch path's: the columns' rays are counted as the tiles are built, the map read back.
  for (const std::string order : {"rays", "tiles"}) {
    const auto o = test::run_umbra("voxel --rays " + (dir / "rays.csv").string() +
                                   " --bounds 0,0,0,100,100,40 --update octomap --order " + order +
                                   " -o " + (dir / (order + ".uvx")).string() + " --footprints " +
                                   (dir / "fp.geojson").string() + " --footprint-heights " +
                                   (dir / (order + ".geojson")).string() + " --height-raster " +
                                   (dir / (order + ".tif")).string());
    ASSERT_EQ(o.exit_code, 0) << o.err;
  }
  EXPECT_TRUE(file_bytes(dir / "rays.tif") == file_bytes(dir / "tiles.tif"));
  EXPECT_TRUE(file_bytes(dir / "rays.geojson") == file_bytes(dir / "tiles.geojson"));
  EXPECT_TRUE(files_under(dir / "rays.uvx") == files_under(dir / "tiles.uvx"));
}

// The bundled Gothenburg footprints are a shapefile whose DBF names no code page and holds a
// Latin-1 field name (OPERATÖR): the GeoJSON keeps every feature and field, in UTF-8.
TEST(CliVoxel, FootprintHeightsOfALatin1ShapefileAreUtf8) {
  test::TempDir dir;
  std::ofstream(dir / "rays.csv") << "x0,y0,z0,x1,y1,z1,state\n"
                                     "147800,6398600,3,147810,6398610,30,los\n"
                                     "147850,6398650,3,147830,6398700,40,blocked\n";
  const auto r = test::run_umbra(
      "-q voxel --rays " + (dir / "rays.csv").string() +
      " --bounds 147720,6398557,-1,147954,6398780,64 --crs EPSG:3007 --origin auto --footprints " +
      (test::data_dir() / "gothenburg" / "buildings.shp").string() + " --footprint-heights " +
      (dir / "lod1.geojson").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string out = file_bytes(dir / "lod1.geojson");
  EXPECT_NE(out.find("\"OPERAT\xc3\x96R\": \"spwmgr\""), std::string::npos);
  EXPECT_EQ(out.find("OPERAT\xd6R"), std::string::npos);
  std::size_t features = 0;
  for (std::size_t at = 0; (at = out.find("\"type\": \"Feature\"", at)) != std::string::npos; ++at)
    ++features;
  EXPECT_EQ(features, 137u);  // every footprint of the shapefile (ogrinfo: 137 features)
}

// The simulator's table carries the sigma each reported position was drawn with; with
// --position-samples and no --position-sigma the map reads it per row, and gives what the flag
// gives for the same sigma; the flag, given, is every row's sigma over the table's.
TEST(CliVoxel, PositionSamplesReadTheTablesOwnSigma) {
  test::TempDir dir;
  const std::string dsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();
  const std::string nav =
      (test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx").string();
  std::ofstream(dir / "pts.csv") << "id,x,y\nstreet,147830.5,6398690.5\nyard,147800.5,6398650.5\n";
  std::ofstream(dir / "two.json")
      << R"({"position_sigma_open_m": 2, "position_sigma_canyon_m": 2})";
  auto r = test::run_umbra("-q simulate " + dsm + " --nav " + nav + " --static " +
                           (dir / "pts.csv").string() + " --config " + (dir / "two.json").string() +
                           " --time 2016-06-06T11:00:00 --until 2016-06-06T11:02:00 -o " +
                           (dir / "sim.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The same table without its two sigma columns (the last two), and with one bad sigma.
  std::ifstream in(dir / "sim.csv");
  std::ofstream bare(dir / "bare.csv"), bad(dir / "bad.csv"), gap(dir / "gap.csv");
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    const std::size_t cut = line.rfind(',', line.rfind(',') - 1);
    bare << line.substr(0, cut) << "\n";
    bad << (rows == 1 ? line.substr(0, cut) + ",-1,0" : line) << "\n";
    gap << (rows == 2 ? line.substr(0, cut) + ",," : line) << "\n";
    ++rows;
  }
  bare.close();
  bad.close();
  gap.close();
  ASSERT_GT(rows, 20);
  const std::string common = " --like " + dsm + " --origin auto --position-samples 3 -o ";
  r = test::run_umbra("-q voxel " + (dir / "sim.csv").string() + " --json" + common +
                      (dir / "own.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["position_samples"], 3);
  EXPECT_EQ(summary["inputs"], rows - 1);
  EXPECT_EQ(summary["observations_with_own_sigma"], rows - 1);
  r = test::run_umbra("-q voxel " + (dir / "bare.csv").string() + " --position-sigma 2 --json" +
                      common + (dir / "flag.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["observations_with_own_sigma"], 0);
  const std::string own = test::file_bytes(dir / "own.ot");
  EXPECT_GT(own.size(), 1000u);
  EXPECT_EQ(own, test::file_bytes(dir / "flag.ot"));
  // The flag, given, is every row's sigma over the table's own: 3 m on both tables, one map.
  r = test::run_umbra("-q voxel " + (dir / "sim.csv").string() + " --position-sigma 3 --json" +
                      common + (dir / "three.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["observations_with_own_sigma"], 0);
  r = test::run_umbra("-q voxel " + (dir / "bare.csv").string() + " --position-sigma 3" + common +
                      (dir / "bare3.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string three = test::file_bytes(dir / "three.ot");
  EXPECT_EQ(three, test::file_bytes(dir / "bare3.ot"));
  EXPECT_NE(three, own);
  // Without either sigma, and with a negative one: one line naming the table, no map.
  r = test::run_umbra("-q voxel " + (dir / "bare.csv").string() + common + (dir / "x.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bare.csv: --position-samples 3 needs the receivers' sigma: an "
                       "rx_sigma_h_m column"),
            std::string::npos)
      << r.err;
  r = test::run_umbra("-q voxel " + (dir / "bad.csv").string() + common + (dir / "y.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("bad.csv: data row 1: rx_sigma_h_m '-1' is not a sigma"), std::string::npos)
      << r.err;
  r = test::run_umbra("-q voxel " + (dir / "gap.csv").string() + common + (dir / "z.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("gap.csv: data row 2: no rx_sigma_h_m (nor rx_sigma_v_m)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.ot"));
  EXPECT_FALSE(std::filesystem::exists(dir / "y.ot"));
  EXPECT_FALSE(std::filesystem::exists(dir / "z.ot"));
}

TEST(CliVoxel, BadInputIsOneLineAndLeavesNoOutput) {
  test::TempDir dir;
  std::ofstream(dir / "nan.csv") << "x0,y0,z0,x1,y1,z1\n1,2,3,4,5,6\n1,nan,3,4,5,6\n";
  auto r = test::run_umbra("voxel --rays " + (dir / "nan.csv").string() +
                           " --bounds 0,0,0,10,10,10 -o " + (dir / "m.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nan.csv:3: y0 'nan' is not a finite number"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.ot"));
  std::ofstream(dir / "ok.csv") << "x0,y0,z0,x1,y1,z1\n147800,6398600,3,147810,6398610,30\n";
  r = test::run_umbra("voxel --rays " + (dir / "ok.csv").string() +
                      " --bounds 147700,6398500,0,147900,6398700,100 --resolution 0.5 -o " +
                      (dir / "m.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--origin auto"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.ot"));
  r = test::run_umbra("voxel --rays " + (dir / "ok.csv").string() +
                      " --bounds 147700,6398500,0,147900,6398700,100 --origin auto -o " +
                      (dir / "m.ot").string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::ofstream(dir / "garbage.ot") << "# Octomap OcTree file\nid OcTree\nsize 99\nres 1\ndata\nxx";
  r = test::run_umbra("voxel --rays " + (dir / "ok.csv").string() +
                      " --bounds 147700,6398500,0,147900,6398700,100 --origin auto --update-map " +
                      (dir / "garbage.ot").string() + " -o " + (dir / "g.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("garbage.ot"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "g.ot"));
  std::ofstream(dir / "state.csv") << "x0,y0,z0,x1,y1,z1,state\n1,2,3,4,5,6,maybe\n";
  r = test::run_umbra("voxel --rays " + (dir / "state.csv").string() +
                      " --bounds 0,0,0,10,10,10 -o " + (dir / "s.ot").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("state.csv:2: state 'maybe'"), std::string::npos) << r.err;
}

TEST(CliVoxel, FitSensorReadsSmartlocsNlosFlagsWithTheOrbits) {
  const auto raw = test::data_dir() / "gnss/smartloc_berlin/tu_chemnitz_berlin_1_raw.csv";
  const std::string nav =
      " --nav " + (test::data_dir() / "gnss/smartloc_berlin/brdc1580.16n").string() + " --nav " +
      (test::data_dir() / "gnss/smartloc_berlin/brdc1580.16g").string();
  auto r = test::run_umbra("-q voxel fit-sensor " + raw.string() + nav + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto doc = nlohmann::json::parse(r.out);
  // The file's GPS and GLONASS rows flagged 0 or 1 (awk over its gnssId and NLOS fields): GPS
  // 143 LOS + 162 NLOS, GLONASS 136 + 70; its SBAS rows and three '#' rows are left out.
  EXPECT_EQ(doc["rows"], 511);
  EXPECT_EQ(doc["los"], 279);
  EXPECT_EQ(doc["received"], 511);
  // The fit minimises the squared error of P(LOS) on these labels; it classifies them better than
  // the phone model it starts from (a u-blox is ~10 dB stronger).
  EXPECT_GT(doc["logistic_score"]["accuracy"].get<double>(),
            doc["starting_model"]["accuracy"].get<double>());
  const auto& s = doc["logistic_score"];
  EXPECT_EQ(s["los_as_los"].get<int>() + s["los_as_blocked"].get<int>(), 279);
  r = test::run_umbra("voxel fit-sensor " + raw.string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("tu_chemnitz_berlin_1_raw.csv: a smartLoc raw export: give its orbits with "
                       "--nav"),
            std::string::npos)
      << r.err;
  test::TempDir dir;
  std::ofstream(dir / "labels.csv") << "el_deg,cn0_dbhz,los\n30,40,1\n";
  r = test::run_umbra("voxel fit-sensor " + (dir / "labels.csv").string() + nav);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("labels.csv: --nav / --sp3 are for a smartLoc raw export"),
            std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace umbra

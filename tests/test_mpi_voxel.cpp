// Voxel maps over MPI ranks (umbra-mpi under mpirun): 2 and 4 ranks give the one-process map,
// height raster and .uvx directory byte for byte under both update rules (rays crossing the
// 256-voxel tiles in every direction; noisy-or also tile group by tile group under a budget), and
// so do 3 ranks on a simulated table read in shares with position samples and 3 ranks continuing a
// map; an unreadable table is one line from rank 0; a rank killed mid-run makes mpirun fail naming
// it, with no output.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>

#include "test_support.hpp"

namespace umbra {
namespace {

using test::file_bytes;
using test::files_under;

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string mpirun(int ranks) {
  return "mpirun --oversubscribe --allow-run-as-root -np " + std::to_string(ranks) + " " +
         std::string(UMBRA_MPI_BINARY) + " -q --threads 1 ";
}

// Rays from street level over a 700 m box: 3 x 3 tiles of 256 voxels at 1 m.
void write_rays(const std::filesystem::path& path, int count) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::ofstream out(path);
  out << "x0,y0,z0,x1,y1,z1,state\n";
  for (int i = 0; i < count; ++i) {
    const double x = 700 * u(rng), y = 700 * u(rng), az = 2 * M_PI * u(rng);
    const double el = (10 + 70 * u(rng)) * M_PI / 180, len = 30 + 270 * u(rng);
    out << x << ',' << y << ",1.5," << x + len * std::sin(az) * std::cos(el) << ','
        << y + len * std::cos(az) * std::cos(el) << ',' << 1.5 + len * std::sin(el) << ','
        << (u(rng) < 0.7 ? "los" : "blocked") << '\n';
  }
}

class MpiVoxel : public ::testing::TestWithParam<std::string> {};

TEST_P(MpiVoxel, TwoAndFourRanksGiveTheOneProcessMapByteForByte) {
  test::TempDir dir;
  write_rays(dir / "rays.csv", 6000);
  const std::string common = "voxel --rays " + (dir / "rays.csv").string() +
                             " --bounds 0,0,0,700,700,60 --resolution 1 --update " + GetParam();
  const auto outputs = [&](const std::string& name) {
    return " -o " + (dir / (name + ".ot")).string() + " --height-raster " +
           (dir / (name + ".tif")).string();
  };
  auto r = test::run_umbra("-q " + common + outputs("one"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(test::run_umbra("-q " + common + " -o " + (dir / "one.uvx").string()).exit_code, 0);
  const std::string one = file_bytes(dir / "one.ot");
  ASSERT_GT(one.size(), 50000u);
  for (const int ranks : {2, 4}) {
    const std::string name = "ranks" + std::to_string(ranks);
    ASSERT_EQ(run(mpirun(ranks) + common + outputs(name) + " --json > " +
                  (dir / (name + ".json")).string()),
              0)
        << ranks;
    EXPECT_TRUE(one == file_bytes(dir / (name + ".ot"))) << ranks << " ranks: the .ot differs";
    EXPECT_TRUE(file_bytes(dir / "one.tif") == file_bytes(dir / (name + ".tif")))
        << ranks << " ranks: the height raster differs";
    const auto json = nlohmann::json::parse(file_bytes(dir / (name + ".json")));
    EXPECT_EQ(json.at("ranks").get<int>(), ranks);
    EXPECT_EQ(json.at("rays").get<std::uint64_t>(), 6000u);
    // Every ray reaches at least one rank; those crossing tile borders (30..300 m rays over
    // 256 m tiles: many) reach several, none more than all of them.
    const auto copies = json.at("ray_copies").get<std::uint64_t>();
    EXPECT_GT(copies, 6000u + 600u) << ranks;
    EXPECT_LE(copies, 6000u * static_cast<std::uint64_t>(ranks));
    EXPECT_GT(json.at("communication_bytes").get<std::uint64_t>(), copies * 40 / ranks);
  }
  ASSERT_EQ(run(mpirun(4) + common + " -o " + (dir / "ranks4.uvx").string()), 0);
  EXPECT_TRUE(files_under(dir / "one.uvx") == files_under(dir / "ranks4.uvx"));
  if (GetParam() != "noisy-or") return;
  // Under a budget below a rank's share, each rank's batches go tile group by tile group, the
  // ranks completing the rays' sums once per batch: the same map.
  ASSERT_EQ(run(mpirun(2) + common + " --memory 16M --swap-dir " + dir.path().string() + " -o " +
                (dir / "paged2.uvx").string() + " --json > " + (dir / "paged2.json").string()),
            0);
  EXPECT_TRUE(files_under(dir / "one.uvx") == files_under(dir / "paged2.uvx"));
  const auto json = nlohmann::json::parse(file_bytes(dir / "paged2.json"));
  ASSERT_TRUE(json.contains("most_tile_groups")) << json.dump();
  EXPECT_GE(json.at("most_tile_groups").get<std::size_t>(), 2u);
}

INSTANTIATE_TEST_SUITE_P(Rules, MpiVoxel, ::testing::Values("noisy-or", "octomap"));

TEST(MpiVoxelTable, ThreeRanksReadTheirSharesWithPositionSamples) {
  test::TempDir dir;
  const std::string dsm = (test::data_dir() / "gothenburg/DSM_KRbig.tif").string();
  const std::string sim = (dir / "day.csv").string();
  // Each epoch's sigma between 1 m (open sky) and 4 m (all blocked): the rows' own differ.
  std::ofstream(dir / "sigma.json")
      << R"({"position_sigma_open_m": 1, "position_sigma_canyon_m": 4})";
  auto r = test::run_umbra(
      "-q simulate " + dsm + " --nav " +
      (test::data_dir() / "gnss/smartloc_berlin/BRDC00WRD_U_20161580000_01D_MN.rnx").string() +
      " --random 250 --box 147720,6398557,147954,6398780 --street " +
      (test::data_dir() / "gothenburg/DEM_KRbig.tif").string() +
      " --time 2016-06-06T00:00:00 --until 2016-06-07T00:00:00 --config " +
      (dir / "sigma.json").string() + " -o " + sim);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string common = "voxel " + sim + " --like " + dsm +
                             " --origin auto --resolution 1 --position-samples 3 "
                             "--position-sigma 2 --passes 2 -o ";
  r = test::run_umbra("-q " + common + (dir / "one.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(run(mpirun(3) + common + (dir / "three.ot").string()), 0);
  const std::string one = file_bytes(dir / "one.ot");
  ASSERT_GT(one.size(), 10000u);
  EXPECT_TRUE(one == file_bytes(dir / "three.ot"));
  // Without the flag every row takes its own rx_sigma_h_m, by its row in the whole table
  // whichever rank reads it.
  const std::string own = "voxel " + sim + " --like " + dsm +
                          " --origin auto --resolution 1 --position-samples 3 --passes 2 -o ";
  r = test::run_umbra("-q " + own + (dir / "own_one.ot").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(run(mpirun(3) + own + (dir / "own_three.ot").string()), 0);
  const std::string own_one = file_bytes(dir / "own_one.ot");
  EXPECT_NE(own_one, one);
  EXPECT_TRUE(own_one == file_bytes(dir / "own_three.ot"));
}

TEST(MpiVoxelUpdate, ContinuingAMapOverRanksEqualsContinuingItInOneProcess) {
  test::TempDir dir;
  write_rays(dir / "a.csv", 2000);
  {
    // The second table: the same generator's rays moved 100 m east.
    std::ifstream in(dir / "a.csv");
    std::ofstream out(dir / "b.csv");
    std::string line;
    std::getline(in, line);
    out << line << '\n';
    while (std::getline(in, line)) {
      double x0, y0, z0, x1, y1, z1;
      char state[16];
      ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%15s", &x0, &y0, &z0, &x1, &y1,
                            &z1, state),
                7);
      out << x0 + 100 << ',' << y0 << ',' << z0 << ',' << x1 + 100 << ',' << y1 << ',' << z1 << ','
          << state << '\n';
    }
  }
  const std::string box = " --bounds 0,0,0,700,700,60 --resolution 1 ";
  const std::string a = (dir / "a.uvx").string();
  ASSERT_EQ(
      test::run_umbra("-q voxel --rays " + (dir / "a.csv").string() + box + "-o " + a).exit_code,
      0);
  const std::string more = "voxel --rays " + (dir / "b.csv").string() + box + "--update-map " + a;
  ASSERT_EQ(test::run_umbra("-q " + more + " -o " + (dir / "one.uvx").string()).exit_code, 0);
  // Rank 0 reads the map whole, the others lazily (under --memory): the same map.
  ASSERT_EQ(
      run(mpirun(3) + more + " --memory 16M -o " + (dir / "three.uvx").string() + " 2>/dev/null"),
      0);
  const auto one = files_under(dir / "one.uvx");
  ASSERT_GT(one.size(), 4u);
  EXPECT_TRUE(one == files_under(dir / "three.uvx"));
}

TEST(MpiVoxelBadInput, AnUnreadableTableIsOneLineFromRankZero) {
  test::TempDir dir;
  const auto out = dir / "map.ot";
  const std::string err = (dir / "err.txt").string();
  EXPECT_NE(run(mpirun(3) + "voxel --rays " + (dir / "missing.csv").string() +
                " --bounds 0,0,0,100,100,50 -o " + out.string() + " 2> " + err),
            0);
  const std::string message = file_bytes(err);
  std::size_t lines = 0;
  for (std::size_t at = message.find("umbra-mpi: error:"); at != std::string::npos;
       at = message.find("umbra-mpi: error:", at + 1))
    ++lines;
  EXPECT_EQ(lines, 1u) << message;
  EXPECT_NE(message.find("missing.csv: cannot open"), std::string::npos) << message;
  EXPECT_EQ(message.find("MPI_ABORT"), std::string::npos) << message;  // every rank left normally
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(MpiVoxelBadInput, AKilledRankFailsTheRunNamingItAndWritesNothing) {
  test::TempDir dir;
  write_rays(dir / "rays.csv", 60000);
  const auto out = dir / "map.ot";
  const std::string err = (dir / "err.txt").string();
  // Rank 1 of this run (its command line names this test's folder; Open MPI's rank variable is
  // in its environment) is killed a second after it has started.
  const std::string script =
      mpirun(2) + "voxel --rays " + (dir / "rays.csv").string() +
      " --bounds 0,0,0,700,700,60 --resolution 0.5 --passes 6 -o " + out.string() + " 2> " + err +
      " & job=$!\nvictim=\nfor i in $(seq 300); do\n  for p in $(pgrep -f " +
      (dir / "rays.csv").string() +
      "); do\n    tr '\\0' '\\n' < /proc/$p/environ 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1 "
      "&& victim=$p\n  done\n  [ -n \"$victim\" ] && break\n  sleep 0.1\ndone\nsleep 1\n"
      "kill -9 $victim\nwait $job";
  std::ofstream(dir / "kill.sh") << script << "\n";
  EXPECT_NE(run("bash " + (dir / "kill.sh").string()), 0);
  const std::string message = file_bytes(err);
  // mpirun: "... process rank 1 with PID ... exited on signal 9 (Killed)".
  EXPECT_NE(message.find("process rank 1"), std::string::npos) << message;
  EXPECT_NE(message.find("signal 9"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find("map.ot"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace umbra

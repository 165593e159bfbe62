// Issue 15 part 4, the part that needs no MPI: how many x/y tiles each ray of a voxel run
// crosses, for square tiles of 50 m to 2 km on the map's box. A rank owning some tiles must see
// every ray that crosses one of them, so the mean count is the factor by which a sharded run
// copies its rays (and, for noisy-or, the partial products it exchanges per pass), and the
// share of rays that cross a border is the share that involves more than one rank.
//   tile_crossings --rays RAYS.csv --bounds XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX [--tiles 50,100,...]
// Rays are clipped to the box as `umbra voxel --rays` clips them (voxel::read_ray_csv).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "voxel/rays.hpp"

namespace {

// The tile index of coordinate v (map frame, from the box's corner) along an axis of `side`
// metres: the box's faces belong to its edge tiles (clipped rays end on them, to float rounding).
std::int64_t tile_of(double v, double tile, double side) {
  const auto last = static_cast<std::int64_t>(std::ceil(side / tile)) - 1;
  return std::clamp(static_cast<std::int64_t>(std::floor(v / tile)), std::int64_t{0}, last);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace umbra;
  CLI::App app("Tiles crossed per ray of a voxel run, per tile size");
  std::string rays_path, bounds_text;
  std::vector<double> tiles = {62.5, 100, 125, 250, 500, 1000, 2000};
  app.add_option("--rays", rays_path, "Rays CSV (x0,y0,z0,x1,y1,z1[,state])")->required();
  app.add_option("--bounds", bounds_text, "XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX")->required();
  app.add_option("--tiles", tiles, "Tile sides in metres")->delimiter(',');
  std::vector<int> ranks = {4, 16, 64, 256, 1024};
  app.add_option("--ranks", ranks, "Square numbers of ranks owning the tiles block-cyclically")
      ->delimiter(',');
  CLI11_PARSE(app, argc, argv);
  try {
    voxel::MapVolume volume;
    double b[6];
    if (std::sscanf(bounds_text.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &b[0], &b[1], &b[2], &b[3],
                    &b[4], &b[5]) != 6)
      throw std::runtime_error("--bounds needs six numbers");
    volume.bounds.min = {b[0], b[1], b[2]};
    volume.bounds.max = {b[3], b[4], b[5]};
    volume.origin = volume.bounds.min;  // tiles start at the box's corner
    volume.validate("--bounds");
    const voxel::RaySet set = voxel::read_ray_csv(rays_path, volume, 4.0);
    const double side_x = b[3] - b[0], side_y = b[4] - b[1];
    double length = 0;
    for (const voxel::VoxelRay& r : set.rays)
      length += std::hypot(r.end[0] - r.origin[0], r.end[1] - r.origin[1]);
    fmt::print(
        "{} rays inside the {:.0f} m x {:.0f} m box (of {} read), mean horizontal length "
        "{:.0f} m\n",
        set.rays.size(), side_x, side_y, set.inputs,
        set.rays.empty() ? 0.0 : length / static_cast<double>(set.rays.size()));
    fmt::print(
        "| tile side m | tiles | rays crossing a border % | mean tiles per ray | max | busiest "
        "tile / mean (path length) |\n");
    fmt::print("|---|---|---|---|---|---|\n");
    for (const double t : tiles) {
      std::uint64_t crossing = 0, total = 0, most = 0;
      const auto nx = static_cast<std::int64_t>(std::ceil(side_x / t));
      const auto ny = static_cast<std::int64_t>(std::ceil(side_y / t));
      // The work a tile's owner does is its rays' voxel incidences, about their horizontal path
      // inside the tile (plus the vertical part, small at these elevations): sampled every metre.
      std::vector<double> path(static_cast<std::size_t>(nx * ny), 0.0);
      for (const voxel::VoxelRay& r : set.rays) {
        // A segment visits 1 + (x lines crossed) + (y lines crossed) tiles (one fewer through a
        // corner exactly, which the float end points make vanishingly rare).
        const auto cell = [t](double v, double side) { return tile_of(v, t, side); };
        const std::uint64_t n =
            1 + static_cast<std::uint64_t>(
                    std::llabs(cell(r.end[0], side_x) - cell(r.origin[0], side_x)) +
                    std::llabs(cell(r.end[1], side_y) - cell(r.origin[1], side_y)));
        const double dx = r.end[0] - r.origin[0], dy = r.end[1] - r.origin[1];
        const double len = std::hypot(dx, dy);
        const int samples = std::max(1, static_cast<int>(std::ceil(len)));
        for (int k = 0; k < samples; ++k) {
          const double f = (k + 0.5) / samples;
          const std::int64_t ix = cell(r.origin[0] + f * dx, side_x);
          const std::int64_t iy = cell(r.origin[1] + f * dy, side_y);
          path[static_cast<std::size_t>(iy * nx + ix)] += len / samples;
        }
        total += n;
        crossing += n > 1;
        most = std::max(most, n);
      }
      const double rays = static_cast<double>(set.rays.size());
      double sum = 0, busiest = 0;
      for (const double p : path) sum += p, busiest = std::max(busiest, p);
      fmt::print("| {:g} | {} | {:.1f} | {:.2f} | {} | {:.2f} |\n", t, nx * ny,
                 100.0 * static_cast<double>(crossing) / rays, static_cast<double>(total) / rays,
                 most, busiest / (sum / static_cast<double>(path.size())));
    }
    // Ranks owning tiles block-cyclically, a sqrt(R) x sqrt(R) pattern repeated over the
    // tiles: rank = (ix mod p) + p (iy mod p). Per rank count and tile side: the busiest rank's
    // path over the mean (the load imbalance) and the distinct ranks a ray reaches (its copies).
    fmt::print(
        "\n| ranks | tile side m | tiles per rank | busiest rank / mean | ranks per ray (copies) "
        "|\n|---|---|---|---|---|\n");
    for (const int R : ranks) {
      const int p = static_cast<int>(std::lround(std::sqrt(R)));
      if (p * p != R) throw std::runtime_error(fmt::format("--ranks {}: not a square", R));
      for (const double t : tiles) {
        const auto nx = static_cast<std::int64_t>(std::ceil(side_x / t));
        const auto ny = static_cast<std::int64_t>(std::ceil(side_y / t));
        if (nx < p || ny < p) continue;
        const auto cell = [t](double v, double side) { return tile_of(v, t, side); };
        std::vector<double> load(static_cast<std::size_t>(R), 0.0);
        std::uint64_t copies = 0;
        std::vector<int> seen;
        for (const voxel::VoxelRay& r : set.rays) {
          const double dx = r.end[0] - r.origin[0], dy = r.end[1] - r.origin[1];
          const double len = std::hypot(dx, dy);
          const int samples = std::max(1, static_cast<int>(std::ceil(len)));
          seen.clear();
          for (int k = 0; k < samples; ++k) {
            const double f = (k + 0.5) / samples;
            const std::int64_t ix = cell(r.origin[0] + f * dx, side_x);
            const std::int64_t iy = cell(r.origin[1] + f * dy, side_y);
            const int rank = static_cast<int>(ix % p + p * (iy % p));
            load[static_cast<std::size_t>(rank)] += len / samples;
            if (std::find(seen.begin(), seen.end(), rank) == seen.end()) seen.push_back(rank);
          }
          copies += seen.size();
        }
        double sum = 0, busiest = 0;
        for (const double l : load) sum += l, busiest = std::max(busiest, l);
        fmt::print("| {} | {:g} | {:g} | {:.2f} | {:.2f} |\n", R, t,
                   static_cast<double>(nx * ny) / R, busiest / (sum / R),
                   static_cast<double>(copies) / static_cast<double>(set.rays.size()));
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tile_crossings: %s\n", e.what());
    return 1;
  }
}

// The city-scale voxel run's input (docs/benchmarks.md, "City scale"): a synthetic city DSM
// (raster/synthetic_city.hpp) SIDE x SIDE metres, receivers 1.5 m above its streets, each with
// K satellites at random azimuths and elevations above 10 degrees, every ray labelled los or
// blocked by marching it through the DSM. Receivers come in street order (bands of 128 m, west
// to east), as drives give them. Writes the rays CSV `umbra voxel --rays` reads and prints the
// --bounds of the volume (the streets' lowest ground - 1 m to 150 m above it).
//   voxel_city_rays --rays N [--side 2000] [--per-receiver 20] [--seed 1] -o rays.csv
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "core/counter_rng.hpp"
#include "raster/synthetic_city.hpp"

int main(int argc, char** argv) {
  using namespace umbra;
  CLI::App app("Rays of a city-scale voxel run over a synthetic city");
  std::uint64_t count = 1000000, seed = 1;
  int side = 2000, per_receiver = 20;
  std::string output;
  app.add_option("--rays", count, "Rays")->check(CLI::Range(1ull, 100000000ull));
  app.add_option("--side", side, "City side, m (1 m DSM cells)")->check(CLI::Range(200, 8000));
  app.add_option("--per-receiver", per_receiver, "Satellites per receiver")
      ->check(CLI::Range(1, 100));
  app.add_option("--seed", seed, "Seed");
  app.add_option("-o", output, "Rays CSV")->required();
  CLI11_PARSE(app, argc, argv);

  raster::SyntheticCity spec;
  spec.width = spec.height = side;
  spec.seed = seed;
  const raster::Raster<float> dsm = raster::synthetic_city(spec);
  const raster::GeoTransform& t = dsm.georef.transform;
  // Ground: no building is 65 m wide, so the lowest surface within 32 m is the street's.
  const auto n = static_cast<std::size_t>(side);
  std::vector<float> rowmin(n * n), ground(n * n);
  const int half = 32;
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      float m = dsm.at(static_cast<std::int64_t>(r), static_cast<std::int64_t>(c));
      for (std::size_t k = c > half ? c - half : 0; k < std::min(n, c + half + 1); ++k)
        m = std::min(m, dsm.at(static_cast<std::int64_t>(r), static_cast<std::int64_t>(k)));
      rowmin[r * n + c] = m;
    }
  for (std::size_t r = 0; r < n; ++r)
    for (std::size_t c = 0; c < n; ++c) {
      float m = rowmin[r * n + c];
      for (std::size_t k = r > half ? r - half : 0; k < std::min(n, r + half + 1); ++k)
        m = std::min(m, rowmin[k * n + c]);
      ground[r * n + c] = m;
    }
  float lowest = 1e9f, highest = -1e9f;
  for (std::size_t i = 0; i < n * n; ++i) {
    lowest = std::min(lowest, ground[i]);
    highest = std::max(highest, dsm.data[i]);
  }
  const double zmin = std::floor(lowest) - 1.0, zmax = zmin + 151.0;

  // Street receivers in street order: bands of 128 m from south to north, west to east in each.
  const CounterRng rng(seed);
  const std::uint64_t receivers = (count + per_receiver - 1) / per_receiver;
  struct Receiver {
    double x, y, z;
  };
  std::vector<Receiver> rx;
  rx.reserve(receivers);
  for (std::uint64_t i = 0, tries = 0; rx.size() < receivers; ++tries) {
    const auto r = static_cast<std::size_t>(rng.uniform(1, tries) * side);
    const auto c = static_cast<std::size_t>(rng.uniform(2, tries) * side);
    const float g = dsm.at(static_cast<std::int64_t>(r), static_cast<std::int64_t>(c));
    if (g - ground[r * n + c] > 0.3f) continue;  // a roof or a wall
    rx.push_back({t.origin_x + (static_cast<double>(c) + 0.5),
                  t.origin_y - (static_cast<double>(r) + 0.5), g + 1.5});
    ++i;
  }
  std::sort(rx.begin(), rx.end(), [&](const Receiver& a, const Receiver& b) {
    const auto band = [&](const Receiver& p) { return std::floor((p.y - t.origin_y) / 128.0); };
    return band(a) != band(b) ? band(a) > band(b) : a.x < b.x;
  });

  std::FILE* out = std::fopen(output.c_str(), "w");
  if (out == nullptr) {
    std::fprintf(stderr, "%s: cannot write\n", output.c_str());
    return 1;
  }
  std::fputs("x0,y0,z0,x1,y1,z1,state\n", out);
  std::uint64_t written = 0, blocked = 0;
  for (std::uint64_t i = 0; i < rx.size() && written < count; ++i)
    for (int s = 0; s < per_receiver && written < count; ++s, ++written) {
      const Receiver& p = rx[i];
      const double az = rng.uniform(3, written) * 2 * std::numbers::pi;
      const double el = (10.0 + 80.0 * rng.uniform(4, written)) * std::numbers::pi / 180.0;
      const double dx = std::sin(az) * std::cos(el), dy = std::cos(az) * std::cos(el),
                   dz = std::sin(el);
      // Blocked where the DSM rises above the ray before it clears the highest roof.
      bool hit = false;
      for (double d = 0.5; !hit; d += 0.5) {
        const double z = p.z + d * dz / std::cos(el);
        if (z > highest) break;
        const double x = p.x + d * dx / std::cos(el), y = p.y + d * dy / std::cos(el);
        const auto c = static_cast<std::int64_t>(std::floor(x - t.origin_x));
        const auto r = static_cast<std::int64_t>(std::floor(t.origin_y - y));
        if (c < 0 || r < 0 || c >= side || r >= side) break;
        hit = dsm.at(r, c) > z;
      }
      blocked += hit;
      const double len = (zmax - p.z) / dz + 1.0;  // past the top: umbra clips to the box
      fmt::print(out, "{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{:.3f},{}\n", p.x, p.y, p.z,
                 p.x + len * dx, p.y + len * dy, p.z + len * dz, hit ? "blocked" : "los");
    }
  if (std::fclose(out) != 0) {
    std::fprintf(stderr, "%s: write error\n", output.c_str());
    return 1;
  }
  std::printf("rays %llu blocked %llu receivers %zu\n", static_cast<unsigned long long>(written),
              static_cast<unsigned long long>(blocked), rx.size());
  std::printf("bounds %.0f,%.0f,%.0f,%.0f,%.0f,%.0f\n", t.origin_x, t.origin_y - side, zmin,
              t.origin_x + side, t.origin_y, zmax - 1.0);
  return 0;
}

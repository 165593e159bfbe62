#include "voxel/rays.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <string>

#include "core/counter_rng.hpp"
#include "core/csv.hpp"
#include "core/error.hpp"
#include "core/line_reader.hpp"

namespace umbra::voxel {
namespace {

// Adds the part of p + t d inside the box, in the map frame; false when it misses.
bool add_clipped(RaySet& set, const MapVolume& volume, const Box3& local, std::array<double, 3> p,
                 const std::array<double, 3>& d, double t_max, float log_ratio, float weight) {
  for (int i = 0; i < 3; ++i) p[i] -= volume.origin[i];
  const auto span = clip_ray(p, d, local);
  if (!span || (*span)[0] >= t_max) {
    ++set.outside;
    return false;
  }
  const double t1 = std::min((*span)[1], t_max);
  VoxelRay ray;
  for (int i = 0; i < 3; ++i) {
    ray.origin[i] = static_cast<float>(p[i] + (*span)[0] * d[i]);
    ray.end[i] = static_cast<float>(p[i] + t1 * d[i]);
  }
  ray.log_ratio = log_ratio;
  ray.weight = weight;
  set.rays.push_back(ray);
  return true;
}

}  // namespace

RaySet rays_from_observations(const gnss::MapObservations& obs, const MapVolume& volume,
                              const SensorModel& model, const PositionSampling& sampling,
                              std::size_t first_row, std::size_t last_row, const RowSigmas* rows) {
  last_row = std::min(last_row, obs.size());
  first_row = std::min(first_row, last_row);
  RaySet set;
  set.inputs = last_row - first_row;
  const Box3 local = volume.local_bounds();
  const CounterRng rng(sampling.seed);
  const float weight = 1.0f / static_cast<float>(sampling.samples);
  set.rays.reserve(set.inputs * static_cast<std::size_t>(sampling.samples));
  constexpr double kDeg = std::numbers::pi / 180.0;
  for (std::size_t i = first_row; i < last_row; ++i) {
    const double az = obs.grid_az_deg[i] * kDeg, el = obs.el_deg[i] * kDeg;
    const std::array<double, 3> d{std::sin(az) * std::cos(el), std::cos(az) * std::cos(el),
                                  std::sin(el)};
    const bool received = obs.received[i] != 0;
    const double log_ratio = received && std::isfinite(obs.cn0_dbhz[i])
                                 ? model.log_ratio(obs.cn0_dbhz[i], obs.el_deg[i])
                             : received ? 0.0  // received with no C/N0 recorded: no evidence
                                        : model.missing_log_ratio();
    if (!received) ++set.missing;
    const auto own = [&](const std::vector<double>& column, double flag) {
      return i < column.size() && std::isfinite(column[i]) ? column[i] : flag;
    };
    const double sigma_h =
        rows != nullptr ? own(rows->h_m, sampling.sigma_h_m) : sampling.sigma_h_m;
    const double sigma_v =
        rows != nullptr ? own(rows->v_m, sampling.sigma_v_m) : sampling.sigma_v_m;
    for (int s = 0; s < sampling.samples; ++s) {
      std::array<double, 3> p{obs.receiver_x(i), obs.receiver_y(i), obs.receiver_z(i)};
      if (sampling.samples > 1) {
        p[0] += sigma_h * rng.normal(1, i, static_cast<std::uint64_t>(s), 0);
        p[1] += sigma_h * rng.normal(1, i, static_cast<std::uint64_t>(s), 1);
        p[2] += sigma_v * rng.normal(1, i, static_cast<std::uint64_t>(s), 2);
      }
      add_clipped(set, volume, local, p, d, std::numeric_limits<double>::infinity(),
                  static_cast<float>(log_ratio), weight);
    }
  }
  return set;
}

RaySet read_ray_csv(const std::filesystem::path& path, const MapVolume& volume,
                    double max_log_ratio) {
  std::ifstream in(path);
  if (!in) fail("{}: cannot open", path.string());
  LineReader lines(in, path.string());
  std::string line;
  if (!lines.next(line))
    fail("{}: empty file (a rays CSV needs a header x0,y0,z0,x1,y1,z1)", path.string());
  const std::vector<std::string> header = csv::split_line(line);
  std::map<std::string, std::size_t> column;
  for (std::size_t i = 0; i < header.size(); ++i) column[header[i]] = i;
  static const char* const kCoordinates[] = {"x0", "y0", "z0", "x1", "y1", "z1"};
  for (const char* name : kCoordinates)
    if (!column.count(name))
      fail("{}:1: no '{}' column (a rays CSV has x0,y0,z0,x1,y1,z1 and optionally state or p_los)",
           path.string(), name);
  const bool has_state = column.count("state") > 0, has_p = column.count("p_los") > 0;
  if (has_state && has_p)
    fail("{}:1: give either a state or a p_los column, not both", path.string());
  std::array<std::size_t, 6> coordinate_field{};
  for (std::size_t k = 0; k < 6; ++k) coordinate_field[k] = column.at(kCoordinates[k]);
  const std::size_t state_field = has_state ? column.at("state") : 0;
  const std::size_t p_field = has_p ? column.at("p_los") : 0;
  RaySet set;
  const Box3 local = volume.local_bounds();
  const auto cap = static_cast<float>(max_log_ratio);
  csv::FieldSplitter splitter;
  while (lines.next(line)) {
    if (line.empty()) continue;
    const std::int64_t n = lines.line_number();
    const std::vector<std::string_view>& f = splitter.split(line);
    if (f.size() < header.size())
      fail("{}:{}: {} fields, the header has {}", path.string(), n, f.size(), header.size());
    std::array<double, 6> c{};
    for (std::size_t k = 0; k < 6; ++k) {
      const std::string_view text = f[coordinate_field[k]];
      const std::optional<double> v = csv::to_number(text);
      if (!v)
        fail("{}:{}: {} '{}' is not a finite number", path.string(), n, kCoordinates[k], text);
      c[k] = *v;
    }
    float log_ratio = cap;  // free
    if (has_state) {
      const std::string_view s = f[state_field];
      if (s == "los")
        log_ratio = cap;
      else if (s == "blocked")
        log_ratio = -cap;
      else
        fail("{}:{}: state '{}' is neither los nor blocked", path.string(), n, s);
    } else if (has_p) {
      const std::string_view text = f[p_field];
      const std::optional<double> p = csv::to_number(text);
      if (!p || !(*p >= 0.0 && *p <= 1.0))
        fail("{}:{}: p_los '{}' is not a probability in [0, 1]", path.string(), n, text);
      const double l = std::log(*p / (1.0 - *p));
      log_ratio = static_cast<float>(std::clamp(l, -max_log_ratio, max_log_ratio));
    }
    ++set.inputs;
    std::array<double, 3> p{c[0], c[1], c[2]}, d{c[3] - c[0], c[4] - c[1], c[5] - c[2]};
    const double length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (length == 0.0) fail("{}:{}: the ray has no length (x0,y0,z0 = x1,y1,z1)", path.string(), n);
    for (double& v : d) v /= length;
    add_clipped(set, volume, local, p, d, length, log_ratio, 1.0f);
  }
  if (set.inputs == 0) fail("{}: no rays after the header", path.string());
  return set;
}

}  // namespace umbra::voxel

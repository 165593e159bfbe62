#pragma once
// The rays of a voxel update, in the map frame: from GNSS observations (receiver towards the
// satellite) or given directly (--rays RAYS.csv), each clipped to the map's box and carrying the
// evidence of its signal as a log-likelihood ratio log P(z | free) - log P(z | blocked).
#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "gnss/map_observations.hpp"
#include "gnss/receiver_sigmas.hpp"
#include "voxel/map_volume.hpp"
#include "voxel/sensor_model.hpp"

namespace umbra::voxel {

struct VoxelRay {
  std::array<float, 3> origin{}, end{};  // map frame (OctoMap's float point3d)
  float log_ratio = 0;                   // > 0: the signal says free; < 0: blocked
  float weight = 1;                      // 1/P for one of P position samples
};

// At most the voxels OctoMap's DDA crosses on the ray: its Manhattan length in voxels plus one
// voxel per axis.
inline double ray_voxel_bound(const VoxelRay& ray, double resolution) {
  const auto d = [&](int a) {
    return ray.end[a] > ray.origin[a] ? ray.end[a] - ray.origin[a] : ray.origin[a] - ray.end[a];
  };
  return (static_cast<double>(d(0)) + d(1) + d(2)) / resolution + 3;
}

struct RaySet {
  std::vector<VoxelRay> rays;
  std::uint64_t inputs = 0;   // observations or CSV rows read
  std::uint64_t outside = 0;  // rays that miss the box (dropped)
  std::uint64_t missing = 0;  // signals predicted but not received (rays with the missing model)
  // Observations spread over their table row's own sigma (set by the caller that passed them).
  std::uint64_t own_sigma = 0;
};

struct PositionSampling {
  int samples = 1;         // P rays per observation
  double sigma_h_m = 0.0;  // receiver position sigma per horizontal axis
  double sigma_v_m = 0.0;  // and vertical
  std::uint64_t seed = 1;
};

// A table's own receiver sigmas, per observation (gnss/receiver_sigmas.hpp): where a row gives
// one, it takes the place of PositionSampling's sigma for that row.
using RowSigmas = gnss::ReceiverSigmas;

// One ray per observation (P with position sampling), from the receiver along the grid
// azimuth and elevation to where it leaves the box; an observation whose receiver lies outside
// the box enters it where the ray does.
// Only rows [first_row, last_row) when given (a rank's share; the position samples are the
// same as those of a run over every row).
// With `rows`, each observation's own sigma where its row gives one.
RaySet rays_from_observations(const gnss::MapObservations& obs, const MapVolume& volume,
                              const SensorModel& model, const PositionSampling& sampling,
                              std::size_t first_row = 0, std::size_t last_row = SIZE_MAX,
                              const RowSigmas* rows = nullptr);

// RAYS.csv: x0,y0,z0,x1,y1,z1 in the CRS (the map's, before --origin), optionally `state`
// (los / blocked) or `p_los` in (0, 1); with neither every ray is free. Each segment is clipped
// to the box. `max_log_ratio` is the evidence of a labelled ray (the sensor model's cap).
RaySet read_ray_csv(const std::filesystem::path& path, const MapVolume& volume,
                    double max_log_ratio);

}  // namespace umbra::voxel

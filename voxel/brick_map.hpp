#pragma once
// The sparse voxel map: hashed bricks of 8 x 8 x 8 float log-odds, each with a bitmask of the
// voxels it knows (a brick costs 2 KiB of values + 64 bytes of mask: 3 % over 4 bytes a voxel
// when it is full). Unknown voxels have no value. Keys are umbra's (OctoMap's where OctoMap has
// them, voxel/octomap_ray.hpp).
#include <array>
#include <cstdint>
#include <memory>
#include <unordered_map>

#include "voxel/octomap_ray.hpp"

namespace umbra::voxel {

class BrickMap {
 public:
  static constexpr int kBrickSide = 8;
  static constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;

  // The voxel's log-odds, or nullptr where it is unknown.
  const float* find(const VoxelKey& key) const;
  // The voxel's log-odds, created at 0 (probability 0.5) where it was unknown.
  float& touch(const VoxelKey& key);

  std::size_t known_voxels() const { return known_; }
  std::size_t bricks() const { return bricks_.size(); }

  // f(key, log_odds) for every known voxel, brick by brick.
  template <class F>
  void for_each(F&& f) const {
    for (const auto& [brick_key, brick] : bricks_) {
      const VoxelKey origin = brick_origin(brick_key);
      for (int i = 0; i < kBrickVoxels; ++i)
        if ((brick->known[static_cast<std::size_t>(i >> 6)] >> (i & 63)) & 1u)
          f(VoxelKey{origin.x + (i & 7), origin.y + ((i >> 3) & 7), origin.z + (i >> 6)},
            brick->value[static_cast<std::size_t>(i)]);
    }
  }

 private:
  struct Brick {
    std::array<float, kBrickVoxels> value{};
    std::array<std::uint64_t, kBrickVoxels / 64> known{};
  };
  // 21 bits per axis of the brick index (keys offset to be non-negative up to 2^24 voxels).
  static std::uint64_t brick_key(const VoxelKey& key);
  static VoxelKey brick_origin(std::uint64_t brick_key);
  static int voxel_index(const VoxelKey& key) {
    return (key.x & 7) | ((key.y & 7) << 3) | ((key.z & 7) << 6);
  }

  std::unordered_map<std::uint64_t, std::unique_ptr<Brick>> bricks_;
  std::size_t known_ = 0;
};

}  // namespace umbra::voxel

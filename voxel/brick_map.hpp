#pragma once
// The sparse voxel map: hashed bricks of 8 x 8 x 8 float log-odds, each with a bitmask of the
// voxels it knows. Bricks live side by side in one array, so a voxel has a stable slot
// (brick * 512 + voxel in brick) that the ray kernels index; a brick costs 2 KiB of values +
// 64 bytes of mask + its hash entry (about 3.5 % over 4 bytes a voxel when it is full).
// Unknown voxels have no value. Keys are umbra's (OctoMap's where OctoMap has them,
// voxel/octomap_ray.hpp); 21 bits of brick index per axis, so +-2^23 voxels per axis.
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "voxel/octomap_ray.hpp"

namespace umbra::voxel {

class BrickMap {
 public:
  static constexpr int kBrickSide = 8;
  static constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;
  static constexpr std::uint32_t kNoSlot = ~std::uint32_t{0};

  // The voxel's log-odds, or nullptr where it is unknown.
  const float* find(const VoxelKey& key) const;
  // The voxel's log-odds, created at `initial` where it was unknown.
  float& touch(const VoxelKey& key, float initial = 0.0f) {
    return values_[touch_slot(key, initial)];
  }
  // The voxel's slot, creating it (at `initial`) where it was unknown.
  std::uint32_t touch_slot(const VoxelKey& key, float initial);
  // The slot of a known voxel, or kNoSlot.
  std::uint32_t slot(const VoxelKey& key) const;

  // For parallel batch building: lookup() may run on many threads at once (each with its own
  // cache) while nothing else changes the map; reserve() creates the brick (serially);
  // claim() makes a voxel known at `initial` and may run concurrently for voxels of different
  // bricks, with add_known() counting what the claims made known.
  struct LookupCache {
    std::uint64_t brick_key = ~std::uint64_t{0};
    std::uint32_t brick = 0;
  };
  // The voxel's slot (known or not) when its brick exists, else kNoSlot.
  std::uint32_t lookup(const VoxelKey& key, LookupCache& cache) const;
  std::uint32_t reserve(const VoxelKey& key);
  bool claim(std::uint32_t slot, float initial) {
    std::uint64_t& word = known_[slot >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (slot & 63);
    if (word & bit) return false;
    word |= bit;
    values_[slot] = initial;
    return true;
  }
  void add_known(std::size_t count) { known_count_ += count; }

  VoxelKey key_of(std::uint32_t slot) const;
  bool known(std::uint32_t slot) const { return (known_[slot >> 6] >> (slot & 63)) & 1u; }
  // Every slot's value (unknown voxels of a brick hold garbage; test known()).
  std::span<float> values() { return values_; }
  std::span<const float> values() const { return values_; }

  std::size_t known_voxels() const { return known_count_; }
  std::size_t bricks() const { return brick_keys_.size(); }
  std::size_t slots() const { return values_.size(); }
  // Bytes held: values, masks, brick keys and the hash (its nodes and buckets).
  std::size_t memory_bytes() const;

  // f(key, log_odds) for every known voxel, brick by brick in creation order.
  template <class F>
  void for_each(F&& f) const {
    for (std::uint32_t b = 0; b < brick_keys_.size(); ++b) {
      const VoxelKey origin = brick_origin(brick_keys_[b]);
      for (int i = 0; i < kBrickVoxels; ++i) {
        const std::uint32_t s = b * kBrickVoxels + static_cast<std::uint32_t>(i);
        if (known(s))
          f(VoxelKey{origin.x + (i & 7), origin.y + ((i >> 3) & 7), origin.z + (i >> 6)},
            values_[s]);
      }
    }
  }

 private:
  static std::uint64_t brick_key(const VoxelKey& key);
  static VoxelKey brick_origin(std::uint64_t brick_key);
  static std::uint32_t voxel_index(const VoxelKey& key) {
    return static_cast<std::uint32_t>((key.x & 7) | ((key.y & 7) << 3) | ((key.z & 7) << 6));
  }

  std::unordered_map<std::uint64_t, std::uint32_t> brick_index_;
  std::vector<std::uint64_t> brick_keys_;
  std::vector<float> values_;
  std::vector<std::uint64_t> known_;  // one bit per slot
  std::size_t known_count_ = 0;
  // The last brick looked up: consecutive voxels of a ray are mostly in one brick.
  mutable std::uint64_t last_key_ = ~std::uint64_t{0};
  mutable std::uint32_t last_brick_ = 0;
};

}  // namespace umbra::voxel

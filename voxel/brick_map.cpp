#include "voxel/brick_map.hpp"

#include "core/error.hpp"

namespace umbra::voxel {
namespace {
constexpr std::int64_t kAxisBias = std::int64_t{1} << 23;  // voxel keys -2^23 .. 2^23 - 1
constexpr std::uint64_t kAxisMask = (std::uint64_t{1} << 21) - 1;
}  // namespace

std::uint64_t BrickMap::brick_key(const VoxelKey& key) {
  const auto axis = [](AxisKey k) {
    const std::int64_t biased = static_cast<std::int64_t>(k) + kAxisBias;
    if (biased < 0 || biased >= 2 * kAxisBias)
      fail("voxel key {} is outside the map's range (+-2^23 voxels per axis)", k);
    return static_cast<std::uint64_t>(biased >> 3);
  };
  return axis(key.x) | (axis(key.y) << 21) | (axis(key.z) << 42);
}

VoxelKey BrickMap::brick_origin(std::uint64_t b) {
  const auto axis = [](std::uint64_t v) {
    return static_cast<AxisKey>(static_cast<std::int64_t>(v << 3) - kAxisBias);
  };
  return {axis(b & kAxisMask), axis((b >> 21) & kAxisMask), axis((b >> 42) & kAxisMask)};
}

std::uint32_t BrickMap::slot(const VoxelKey& key) const {
  const std::uint64_t b = brick_key(key);
  std::uint32_t brick;
  if (b == last_key_) {
    brick = last_brick_;
  } else {
    const auto it = brick_index_.find(b);
    if (it == brick_index_.end()) return kNoSlot;
    brick = it->second;
    last_key_ = b;
    last_brick_ = brick;
  }
  const std::uint32_t s = brick * kBrickVoxels + voxel_index(key);
  return known(s) ? s : kNoSlot;
}

const float* BrickMap::find(const VoxelKey& key) const {
  const std::uint32_t s = slot(key);
  return s == kNoSlot ? nullptr : &values_[s];
}

std::uint32_t BrickMap::touch_slot(const VoxelKey& key, float initial) {
  const std::uint32_t s = reserve(key);
  if (claim(s, initial)) ++known_count_;
  return s;
}

std::uint32_t BrickMap::lookup(const VoxelKey& key, LookupCache& cache) const {
  const std::uint64_t b = brick_key(key);
  if (b != cache.brick_key) {
    const auto it = brick_index_.find(b);
    if (it == brick_index_.end()) return kNoSlot;
    cache.brick_key = b;
    cache.brick = it->second;
  }
  return cache.brick * kBrickVoxels + voxel_index(key);
}

std::uint32_t BrickMap::reserve(const VoxelKey& key) {
  const std::uint64_t b = brick_key(key);
  if (b == last_key_) return last_brick_ * kBrickVoxels + voxel_index(key);
  const auto [it, inserted] =
      brick_index_.try_emplace(b, static_cast<std::uint32_t>(brick_keys_.size()));
  if (inserted) {
    if (brick_keys_.size() >= (std::size_t{1} << 32) / kBrickVoxels - 1)
      fail("the voxel map is full ({} bricks of {} voxels)", brick_keys_.size(), kBrickVoxels);
    brick_keys_.push_back(b);
    values_.resize(values_.size() + kBrickVoxels);
    known_.resize(known_.size() + kBrickVoxels / 64);
  }
  last_key_ = b;
  last_brick_ = it->second;
  return it->second * kBrickVoxels + voxel_index(key);
}

VoxelKey BrickMap::key_of(std::uint32_t s) const {
  const VoxelKey origin = brick_origin(brick_keys_[s / kBrickVoxels]);
  const auto i = static_cast<AxisKey>(s % kBrickVoxels);
  return {origin.x + (i & 7), origin.y + ((i >> 3) & 7), origin.z + (i >> 6)};
}

std::size_t BrickMap::memory_bytes() const {
  // An unordered_map node holds the pair and a next pointer (and, in libstdc++, no hash for
  // integer keys); each bucket is one pointer.
  const std::size_t node = sizeof(void*) + sizeof(std::pair<const std::uint64_t, std::uint32_t>);
  return values_.capacity() * sizeof(float) + known_.capacity() * sizeof(std::uint64_t) +
         brick_keys_.capacity() * sizeof(std::uint64_t) + brick_index_.size() * node +
         brick_index_.bucket_count() * sizeof(void*);
}

}  // namespace umbra::voxel

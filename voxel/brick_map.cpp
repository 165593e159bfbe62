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

const float* BrickMap::find(const VoxelKey& key) const {
  const auto it = bricks_.find(brick_key(key));
  if (it == bricks_.end()) return nullptr;
  const int i = voxel_index(key);
  if (((it->second->known[static_cast<std::size_t>(i >> 6)] >> (i & 63)) & 1u) == 0) return nullptr;
  return &it->second->value[static_cast<std::size_t>(i)];
}

float& BrickMap::touch(const VoxelKey& key) {
  auto& brick = bricks_[brick_key(key)];
  if (!brick) brick = std::make_unique<Brick>();
  const int i = voxel_index(key);
  std::uint64_t& word = brick->known[static_cast<std::size_t>(i >> 6)];
  const std::uint64_t bit = std::uint64_t{1} << (i & 63);
  if ((word & bit) == 0) {
    word |= bit;
    ++known_;
    brick->value[static_cast<std::size_t>(i)] = 0.0f;
  }
  return brick->value[static_cast<std::size_t>(i)];
}

}  // namespace umbra::voxel

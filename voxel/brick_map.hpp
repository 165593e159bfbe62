#pragma once
// The sparse voxel map: hashed bricks of 8 x 8 x 8 float log-odds, each with a bitmask of the
// voxels it knows and one of the voxels the current run touched. Bricks live side by side in
// one array, so a voxel has a slot (brick * 512 + voxel in brick) that the ray kernels index;
// a brick costs 2 KiB of values + 128 bytes of masks + 36 bytes of key, stamp and hash slots
// (8 % over 4 bytes a voxel when it is full). A brick whose 512 voxels are known and hold one value
// (all clamped free, say) collapses to that value (uniform: 16 bytes and a hash entry) and expands
// again when a ray reaches it; bricks may also be erased and inserted whole (paging to disk,
// voxel/tile_store.hpp), their slots reused. Unknown voxels have no value. Keys are umbra's
// (OctoMap's where OctoMap has them, voxel/octomap_ray.hpp); 21 bits of brick index per axis,
// so +-2^23 voxels per axis.
#include <array>
#include <atomic>
#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/default_init_allocator.hpp"
#include "voxel/brick_index.hpp"
#include "voxel/octomap_ray.hpp"

namespace umbra::voxel {

class BrickMap {
 public:
  static constexpr int kBrickSide = 8;
  static constexpr int kBrickVoxels = kBrickSide * kBrickSide * kBrickSide;
  static constexpr int kMaskWords = kBrickVoxels / 64;
  static constexpr std::uint32_t kNoSlot = ~std::uint32_t{0};
  // Voxel keys -2^23 .. 2^23 - 1 per axis are biased by this to index bricks.
  static constexpr std::int64_t kAxisBias = std::int64_t{1} << 23;
  using BrickKey = std::uint64_t;  // 21 bits of brick index per axis: x | y << 21 | z << 42
  using Mask = std::array<std::uint64_t, kMaskWords>;
  struct Uniform {
    float value = 0;
    bool touched = false;  // every voxel touched by the current run (or none)
  };

  static BrickKey brick_key(const VoxelKey& key) {
    const auto axis = [](AxisKey k) {
      const std::int64_t biased = static_cast<std::int64_t>(k) + kAxisBias;
      if (biased < 0 || biased >= 2 * kAxisBias) outside_range(k);
      return static_cast<std::uint64_t>(biased >> 3);
    };
    return axis(key.x) | (axis(key.y) << 21) | (axis(key.z) << 42);
  }
  static VoxelKey brick_origin(BrickKey key);
  // The brick's index along x or y (0 .. 2^21 - 1).
  static std::uint32_t brick_x(BrickKey key) { return key & kAxisMask; }
  static std::uint32_t brick_y(BrickKey key) { return (key >> 21) & kAxisMask; }

  // The voxel's log-odds, or nullptr where it is unknown.
  const float* find(const VoxelKey& key) const;
  // The voxel's log-odds, created at `initial` where it was unknown.
  float& touch(const VoxelKey& key, float initial = 0.0f) {
    return values_[touch_slot(key, initial)];
  }
  // The voxel's slot, creating it (at `initial`) where it was unknown.
  std::uint32_t touch_slot(const VoxelKey& key, float initial);

  // For parallel batch building: lookup() may run on many threads at once (each with its own
  // cache, which lives no longer than the map stays unchanged) while nothing else changes the
  // map; reserve() creates or expands the brick (serially); claim() makes a voxel known at
  // `initial` and claim_touched() marks it, and may run concurrently for voxels of different
  // bricks, with add_known() counting what the claims made known.
  struct LookupCache {
    BrickKey brick_key = ~BrickKey{0};
    std::uint32_t brick = BrickIndex::kNone;  // the brick of brick_key, or kNone: not dense
  };
  // The voxel's slot (known or not) when its brick is dense, else kNoSlot.
  std::uint32_t lookup(const VoxelKey& key, LookupCache& cache) const {
    const BrickKey b = brick_key(key);
    if (b != cache.brick_key) {
      cache.brick_key = b;
      cache.brick = brick_index_.find(b);
    }
    if (cache.brick == BrickIndex::kNone) return kNoSlot;
    return cache.brick * kBrickVoxels + voxel_index(key);
  }
  std::uint32_t reserve(const VoxelKey& key) {
    return reserve_brick(brick_key(key)) * kBrickVoxels + voxel_index(key);
  }
  // The brick's number, creating it (or expanding a uniform one) where it is not dense.
  std::uint32_t reserve_brick(BrickKey key);
  bool claim(std::uint32_t slot, float initial) {
    if (test_and_set(known_, slot)) return false;
    values_[slot] = initial;
    return true;
  }
  void add_known(std::size_t count) { known_count_ += count; }
  // Marks the voxel touched in this run and known (at `initial` where it was not): bit 0 of the
  // result says it was unknown, bit 1 that it was untouched.
  unsigned claim_touched(std::uint32_t slot, float initial) {
    const std::size_t w = slot >> 6;
    const std::uint64_t bit = std::uint64_t{1} << (slot & 63);
    if (known_[w] & touched_[w] & bit) return 0;
    unsigned result = 0;
    if (!(touched_[w] & bit)) {
      touched_[w] |= bit;
      result |= 2u;
    }
    if (!(known_[w] & bit)) {
      known_[w] |= bit;
      values_[slot] = initial;
      result |= 1u;
    }
    return result;
  }
  // Known and touched in this run (claim_touched() would change nothing).
  bool claimed(std::uint32_t slot) const {
    return (known_[slot >> 6] & touched_[slot >> 6]) >> (slot & 63) & 1u;
  }
  // mark_used() for threads marking bricks that other threads may mark in the same batch.
  void mark_used_shared(std::uint32_t slot, std::uint32_t batch) {
    std::atomic_ref<std::uint32_t> used(used_[slot / kBrickVoxels]);
    if (used.load(std::memory_order_relaxed) != batch) used.store(batch, std::memory_order_relaxed);
  }
  void clear_touched();
  // The batch that last used the voxel's brick (least recently used tiles are paged out first).
  void mark_used(std::uint32_t slot, std::uint32_t batch) { used_[slot / kBrickVoxels] = batch; }
  std::uint32_t last_used(std::uint32_t brick) const { return used_[brick]; }

  // Sets bit `slot` of a per-slot bitmask; true when it was already set.
  static bool test_and_set(std::vector<std::uint64_t>& bits, std::uint32_t slot) {
    std::uint64_t& word = bits[slot >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (slot & 63);
    const bool was = word & bit;
    word |= bit;
    return was;
  }

  VoxelKey key_of(std::uint32_t slot) const;
  bool known(std::uint32_t slot) const { return (known_[slot >> 6] >> (slot & 63)) & 1u; }
  // Every slot's value (unknown voxels hold garbage; test known()).
  std::span<float> values() { return values_; }
  std::span<const float> values() const { return values_; }

  std::size_t known_voxels() const { return known_count_; }
  std::size_t bricks() const { return brick_index_.size() + uniform_.size(); }
  std::size_t dense_bricks() const { return brick_index_.size(); }
  std::size_t uniform_bricks() const { return uniform_.size(); }
  std::size_t slots() const { return values_.size(); }
  // Slots the arrays hold room for before they must move (reserve_capacity).
  std::size_t slot_capacity() const { return values_.capacity(); }
  // Bytes held: values, masks, brick keys, free list and both hashes (nodes and buckets).
  std::size_t memory_bytes() const;
  // Bytes a dense brick costs (values, masks, key, hash node and bucket).
  static constexpr std::size_t kDenseBrickBytes =
      kBrickVoxels * sizeof(float) + 2 * sizeof(Mask) + sizeof(BrickKey) + 4 + 2 * 12;

  // Room for this many dense bricks without moving the arrays (address space only: pages
  // become memory as bricks fill them), so that growing past a budget never copies the map.
  void reserve_capacity(std::size_t bricks);
  // Forgets every brick, keeping the arrays' room (a scratch map reused tile after tile).
  void clear();

  // Collapses every dense brick whose voxels are all known with one value (bit for bit) and
  // all or none touched; returns how many did.
  std::size_t collapse_uniform();
  // Whole bricks out and in (paging). erase_brick forgets a dense brick's voxels.
  void erase_brick(std::uint32_t brick);
  void erase_uniform(BrickKey key);
  void insert_dense(BrickKey key, std::span<const float> values, const Mask& known,
                    const Mask& touched);
  void insert_uniform(BrickKey key, Uniform u);

  // f(key, brick) for every dense brick, f(key, uniform) for every uniform one.
  template <class F>
  void for_each_dense(F&& f) const {
    for (std::uint32_t b = 0; b < brick_keys_.size(); ++b)
      if (brick_keys_[b] != kFreeBrick) f(brick_keys_[b], b);
  }
  template <class F>
  void for_each_uniform(F&& f) const {
    for (const auto& [key, u] : uniform_) f(key, u);
  }
  BrickKey key_of_brick(std::uint32_t brick) const { return brick_keys_[brick]; }
  const Uniform* find_uniform(BrickKey key) const {
    const auto it = uniform_.find(key);
    return it == uniform_.end() ? nullptr : &it->second;
  }
  bool has_brick(BrickKey key) const {
    return brick_index_.contains(key) || uniform_.count(key) != 0;
  }
  Mask known_mask(std::uint32_t brick) const { return mask(known_, brick); }
  Mask touched_mask(std::uint32_t brick) const { return mask(touched_, brick); }
  std::span<const float> brick_values(std::uint32_t brick) const {
    return std::span<const float>(values_).subspan(std::size_t{brick} * kBrickVoxels, kBrickVoxels);
  }

  // f(key, log_odds) for every known voxel: dense bricks by slot, then uniform ones.
  template <class F>
  void for_each(F&& f) const {
    for_each_dense([&](BrickKey key, std::uint32_t b) {
      const VoxelKey origin = brick_origin(key);
      for (int i = 0; i < kBrickVoxels; ++i) {
        const std::uint32_t s = b * kBrickVoxels + static_cast<std::uint32_t>(i);
        if (known(s)) f(voxel_at(origin, i), values_[s]);
      }
    });
    for_each_uniform([&](BrickKey key, const Uniform& u) {
      const VoxelKey origin = brick_origin(key);
      for (int i = 0; i < kBrickVoxels; ++i) f(voxel_at(origin, i), u.value);
    });
  }

  static VoxelKey voxel_at(const VoxelKey& origin, int i) {
    return {origin.x + (i & 7), origin.y + ((i >> 3) & 7), origin.z + (i >> 6)};
  }

 private:
  static constexpr std::uint64_t kAxisMask = (std::uint64_t{1} << 21) - 1;
  static constexpr BrickKey kFreeBrick = ~BrickKey{0};
  [[noreturn]] static void outside_range(AxisKey k);
  static std::uint32_t voxel_index(const VoxelKey& key) {
    return static_cast<std::uint32_t>((key.x & 7) | ((key.y & 7) << 3) | ((key.z & 7) << 6));
  }
  static Mask mask(const std::vector<std::uint64_t>& bits, std::uint32_t brick) {
    Mask m;
    for (int w = 0; w < kMaskWords; ++w) m[w] = bits[std::size_t{brick} * kMaskWords + w];
    return m;
  }
  std::uint32_t new_brick(BrickKey key);  // a slot range for `key`, masks cleared
  void advise_arrays() const;             // huge pages for the per-slot arrays
  void forget_cache() { last_key_ = kFreeBrick; }

  BrickIndex brick_index_;
  std::unordered_map<BrickKey, Uniform> uniform_;
  std::vector<BrickKey> brick_keys_;  // kFreeBrick for a free slot range
  std::vector<std::uint32_t> free_;   // free bricks, reused last freed first
  // Written before read: a voxel's value only once its known bit is set (claim_touched), so new
  // bricks' values are left unwritten and their pages are first touched by the parallel claims.
  std::vector<float, DefaultInitAllocator<float>> values_;
  std::vector<std::uint64_t> known_, touched_;  // one bit per slot
  std::vector<std::uint32_t> used_;             // per brick
  std::size_t known_count_ = 0;
  // The last brick reserve() met: consecutive voxels are mostly in one brick.
  BrickKey last_key_ = kFreeBrick;
  std::uint32_t last_brick_ = 0;
};

}  // namespace umbra::voxel

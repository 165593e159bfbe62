#include "voxel/brick_map.hpp"

#include <algorithm>
#include <bit>
#include <cstring>

#include "core/error.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace umbra::voxel {
namespace {
constexpr std::uint64_t kAllVoxels = ~std::uint64_t{0};

// Asks for transparent huge pages on a vector's whole buffer: a city map's values are gigabytes
// filled front to back, and at 4 KiB a page the first touches cost a third of a run in the
// kernel's fault handler (measured on the city set). A hint: a no-op where THP is off.
template <class T, class A>
void advise_huge_pages(const std::vector<T, A>& v) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t end = begin + v.capacity() * sizeof(T);
  const std::uintptr_t first = (begin + kHuge - 1) & ~(kHuge - 1), last = end & ~(kHuge - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
#else
  (void)v;
#endif
}
}  // namespace

void BrickMap::outside_range(AxisKey k) {
  fail("voxel key {} is outside the map's range (+-2^23 voxels per axis)", k);
}

VoxelKey BrickMap::brick_origin(BrickKey b) {
  const auto axis = [](std::uint64_t v) {
    return static_cast<AxisKey>(static_cast<std::int64_t>(v << 3) - kAxisBias);
  };
  return {axis(b & kAxisMask), axis((b >> 21) & kAxisMask), axis((b >> 42) & kAxisMask)};
}

const float* BrickMap::find(const VoxelKey& key) const {
  const BrickKey b = brick_key(key);
  if (const std::uint32_t brick = brick_index_.find(b); brick != BrickIndex::kNone) {
    const std::uint32_t s = brick * kBrickVoxels + voxel_index(key);
    return known(s) ? &values_[s] : nullptr;
  }
  const auto u = uniform_.find(b);
  return u == uniform_.end() ? nullptr : &u->second.value;
}

std::uint32_t BrickMap::touch_slot(const VoxelKey& key, float initial) {
  const std::uint32_t s = reserve(key);
  if (claim(s, initial)) ++known_count_;
  return s;
}

std::uint32_t BrickMap::new_brick(BrickKey key) {
  std::uint32_t b;
  if (!free_.empty()) {
    b = free_.back();
    free_.pop_back();
    brick_keys_[b] = key;
    used_[b] = 0;
  } else {
    if (brick_keys_.size() >= (std::size_t{1} << 32) / kBrickVoxels - 1)
      fail("the voxel map is full ({} bricks of {} voxels in memory)", brick_keys_.size(),
           kBrickVoxels);
    b = static_cast<std::uint32_t>(brick_keys_.size());
    brick_keys_.push_back(key);
    used_.push_back(0);
    const std::size_t capacity = values_.capacity();
    values_.resize(values_.size() + kBrickVoxels);
    known_.resize(known_.size() + kMaskWords, 0);
    touched_.resize(touched_.size() + kMaskWords, 0);
    if (values_.capacity() != capacity) advise_arrays();
  }
  brick_index_.insert(key, b);
  return b;
}

std::uint32_t BrickMap::reserve_brick(BrickKey b) {
  if (b == last_key_) return last_brick_;
  std::uint32_t brick;
  if (const std::uint32_t found = brick_index_.find(b); found != BrickIndex::kNone) {
    brick = found;
  } else if (const auto u = uniform_.find(b); u != uniform_.end()) {
    // A uniform brick expands: its voxels stay known, now one value each.
    const Uniform uniform = u->second;
    uniform_.erase(u);
    brick = new_brick(b);
    std::fill_n(values_.begin() + std::ptrdiff_t{brick} * kBrickVoxels, kBrickVoxels,
                uniform.value);
    std::fill_n(known_.begin() + std::ptrdiff_t{brick} * kMaskWords, kMaskWords, kAllVoxels);
    std::fill_n(touched_.begin() + std::ptrdiff_t{brick} * kMaskWords, kMaskWords,
                uniform.touched ? kAllVoxels : 0);
  } else {
    brick = new_brick(b);
  }
  last_key_ = b;
  last_brick_ = brick;
  return brick;
}

void BrickMap::reserve_capacity(std::size_t bricks) {
  bricks = std::min(bricks, (std::size_t{1} << 32) / kBrickVoxels);
  values_.reserve(bricks * kBrickVoxels);
  known_.reserve(bricks * kMaskWords);
  touched_.reserve(bricks * kMaskWords);
  brick_keys_.reserve(bricks);
  used_.reserve(bricks);
  advise_arrays();
}

void BrickMap::clear() {
  brick_index_.clear();
  uniform_.clear();
  brick_keys_.clear();
  free_.clear();
  values_.clear();
  known_.clear();
  touched_.clear();
  used_.clear();
  known_count_ = 0;
  forget_cache();
}

void BrickMap::advise_arrays() const {
  advise_huge_pages(values_);
  advise_huge_pages(known_);
  advise_huge_pages(touched_);
}

void BrickMap::clear_touched() {
  std::fill(touched_.begin(), touched_.end(), 0);
  for (auto& [key, u] : uniform_) u.touched = false;
}

VoxelKey BrickMap::key_of(std::uint32_t s) const {
  return voxel_at(brick_origin(brick_keys_[s / kBrickVoxels]), static_cast<int>(s % kBrickVoxels));
}

std::size_t BrickMap::collapse_uniform() {
  std::size_t collapsed = 0;
  for (std::uint32_t b = 0; b < brick_keys_.size(); ++b) {
    if (brick_keys_[b] == kFreeBrick) continue;
    const std::size_t w0 = std::size_t{b} * kMaskWords;
    const auto all = [&](const std::vector<std::uint64_t>& bits, std::uint64_t word) {
      for (int w = 0; w < kMaskWords; ++w)
        if (bits[w0 + w] != word) return false;
      return true;
    };
    if (!all(known_, kAllVoxels)) continue;
    const bool touched = all(touched_, kAllVoxels);
    if (!touched && !all(touched_, 0)) continue;
    const float* v = values_.data() + std::size_t{b} * kBrickVoxels;
    const auto first = std::bit_cast<std::uint32_t>(v[0]);
    bool same = true;
    for (int i = 1; i < kBrickVoxels && same; ++i)
      same = std::bit_cast<std::uint32_t>(v[i]) == first;
    if (!same) continue;
    const BrickKey key = brick_keys_[b];
    const Uniform u{v[0], touched};
    erase_brick(b);
    insert_uniform(key, u);
    ++collapsed;
  }
  return collapsed;
}

void BrickMap::erase_brick(std::uint32_t b) {
  const std::size_t w0 = std::size_t{b} * kMaskWords;
  for (int w = 0; w < kMaskWords; ++w) {
    known_count_ -= static_cast<std::size_t>(std::popcount(known_[w0 + w]));
    known_[w0 + w] = 0;
    touched_[w0 + w] = 0;
  }
  brick_index_.erase(brick_keys_[b]);
  brick_keys_[b] = kFreeBrick;
  free_.push_back(b);
  forget_cache();
}

void BrickMap::erase_uniform(BrickKey key) {
  if (uniform_.erase(key) != 0) known_count_ -= kBrickVoxels;
}

void BrickMap::insert_dense(BrickKey key, std::span<const float> values, const Mask& known,
                            const Mask& touched) {
  if (brick_index_.contains(key) || uniform_.count(key) != 0)
    fail("brick {:#x} is inserted twice", key);
  const std::uint32_t b = new_brick(key);
  std::copy(values.begin(), values.begin() + kBrickVoxels,
            values_.begin() + std::ptrdiff_t{b} * kBrickVoxels);
  for (int w = 0; w < kMaskWords; ++w) {
    known_[std::size_t{b} * kMaskWords + w] = known[w];
    touched_[std::size_t{b} * kMaskWords + w] = touched[w];
    known_count_ += static_cast<std::size_t>(std::popcount(known[w]));
  }
  forget_cache();
}

void BrickMap::insert_uniform(BrickKey key, Uniform u) {
  if (brick_index_.contains(key) || !uniform_.emplace(key, u).second)
    fail("brick {:#x} is inserted twice", key);
  known_count_ += kBrickVoxels;
}

std::size_t BrickMap::memory_bytes() const {
  // The arrays' sizes, not capacities: the room beyond the size of a large array is address
  // space that no page backs until it is used. An unordered_map node holds the pair and a next
  // pointer (and, in libstdc++, no hash for integer keys); each bucket is one pointer.
  const std::size_t uniform_node = sizeof(void*) + sizeof(std::pair<const BrickKey, Uniform>);
  return values_.size() * sizeof(float) +
         (known_.size() + touched_.size()) * sizeof(std::uint64_t) +
         brick_keys_.size() * sizeof(BrickKey) +
         (free_.capacity() + used_.size()) * sizeof(std::uint32_t) + brick_index_.memory_bytes() +
         uniform_.size() * uniform_node + uniform_.bucket_count() * sizeof(void*);
}

}  // namespace umbra::voxel

#pragma once
// Brick key -> brick number: an open-addressing hash table (linear probing, Fibonacci hashing,
// at most half full, backward-shift erase so no tombstones). A lookup is one or two probes of
// two flat arrays, where std::unordered_map chases a node pointer per lookup; lookups are on
// every ray's path through the map.
#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace umbra::voxel {

class BrickIndex {
 public:
  static constexpr std::uint32_t kNone = ~std::uint32_t{0};
  // Brick keys use 63 bits (3 x 21), so this one never occurs.
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};

  std::uint32_t find(std::uint64_t key) const {
    if (size_ == 0) return kNone;
    for (std::size_t i = home(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == kEmpty) return kNone;
    }
  }
  bool contains(std::uint64_t key) const { return find(key) != kNone; }
  // The key's value, inserting `value` where the key is absent (second: inserted).
  std::pair<std::uint32_t, bool> insert(std::uint64_t key, std::uint32_t value);
  bool erase(std::uint64_t key);
  // Forgets every key, keeping the table's room.
  void clear() {
    std::fill(keys_.begin(), keys_.end(), kEmpty);
    size_ = 0;
  }
  std::size_t size() const { return size_; }
  std::size_t memory_bytes() const {
    return keys_.capacity() * sizeof(std::uint64_t) + values_.capacity() * sizeof(std::uint32_t);
  }

 private:
  std::size_t home(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  void grow();

  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t size_ = 0, mask_ = 0;
  int shift_ = 64;
};

}  // namespace umbra::voxel

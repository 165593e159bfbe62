#include "voxel/brick_index.hpp"

namespace umbra::voxel {

void BrickIndex::grow() {
  std::vector<std::uint64_t> old_keys = std::move(keys_);
  std::vector<std::uint32_t> old_values = std::move(values_);
  const std::size_t capacity = old_keys.empty() ? 64 : 2 * old_keys.size();
  keys_.assign(capacity, kEmpty);
  values_.assign(capacity, 0);
  mask_ = capacity - 1;
  shift_ = 64;
  for (std::size_t c = capacity; c > 1; c >>= 1) --shift_;
  for (std::size_t i = 0; i < old_keys.size(); ++i) {
    if (old_keys[i] == kEmpty) continue;
    std::size_t j = home(old_keys[i]);
    while (keys_[j] != kEmpty) j = (j + 1) & mask_;
    keys_[j] = old_keys[i];
    values_[j] = old_values[i];
  }
}

std::pair<std::uint32_t, bool> BrickIndex::insert(std::uint64_t key, std::uint32_t value) {
  if (2 * (size_ + 1) > keys_.size()) grow();
  std::size_t i = home(key);
  for (; keys_[i] != kEmpty; i = (i + 1) & mask_)
    if (keys_[i] == key) return {values_[i], false};
  keys_[i] = key;
  values_[i] = value;
  ++size_;
  return {value, true};
}

bool BrickIndex::erase(std::uint64_t key) {
  if (size_ == 0) return false;
  std::size_t i = home(key);
  for (; keys_[i] != key; i = (i + 1) & mask_)
    if (keys_[i] == kEmpty) return false;
  // Backward shift: move later entries of the probe run into the hole while that keeps each
  // reachable from its home slot.
  for (std::size_t j = (i + 1) & mask_; keys_[j] != kEmpty; j = (j + 1) & mask_) {
    const std::size_t k = home(keys_[j]);
    const bool stays = i <= j ? (i < k && k <= j) : (i < k || k <= j);
    if (stays) continue;
    keys_[i] = keys_[j];
    values_[i] = values_[j];
    i = j;
  }
  keys_[i] = kEmpty;
  --size_;
  return true;
}

}  // namespace umbra::voxel

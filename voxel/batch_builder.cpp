#include "voxel/batch_builder.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>

#include "core/error.hpp"
#include "kernels/host_workers.hpp"

namespace umbra::voxel {
namespace {

constexpr std::size_t kTraversalChunk = 256;  // rays per parallel traversal task

// At most the incidences of rays [first, last): the DDA crosses at most a ray's Manhattan length
// in voxels plus one voxel per axis.
std::size_t incidence_bound(std::span<const VoxelRay> rays, std::size_t first, std::size_t last,
                            double resolution) {
  double bound = 0;
  for (std::size_t r = first; r < last; ++r) bound += ray_voxel_bound(rays[r], resolution);
  return static_cast<std::size_t>(bound) + 1;
}

}  // namespace

void BatchBuilder::build(std::span<const VoxelRay> rays, bool numbered, const RayKeys* keys_of) {
  const std::size_t chunks = (rays.size() + kTraversalChunk - 1) / kTraversalChunk;
  if (chunks_.size() < chunks) chunks_.resize(chunks);
  // One worker takes the incidences in batch order; several take theirs from bins or runs.
  parts_ = kernels::host_worker_count();
  const kernels::VoxelSlotOwner part_of(parts_);
  const bool keep_keys = evidence_ != nullptr;
  // Traversal and lookup of existing bricks: the found slots counted per partition (numbered)
  // or added to their partition's run.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const tbb::blocked_range<
                                                                       std::size_t>& range) {
    std::vector<VoxelKey> keys;
    BrickMap::LookupCache cache;
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      Chunk& out = chunks_[c];
      out.keys.clear();
      out.lengths.clear();
      out.slots.clear();
      out.missed.clear();
      out.missing_bricks.clear();
      out.part_counts.assign(parts_, {});
      out.made = {};
      const std::size_t last = std::min(rays.size(), (c + 1) * kTraversalChunk);
      // Room for the chunk's incidences up front: grown by doubling, these vectors are
      // copied at each step and fault in fresh pages (mapped and unmapped afresh under
      // glibc's default mmap threshold), in every thread at once. Not when only some
      // tiles' voxels are kept, or given (a tile group's pieces): the whole rays' bound would
      // then be mostly unused.
      const std::size_t bound =
          keep_ || keys_of != nullptr
              ? 0
              : incidence_bound(rays, c * kTraversalChunk, last, grid_.resolution());
      if (numbered)
        out.slots.reserve(bound);
      else
        out.clear_runs(parts_, bound / parts_ + kTraversalChunk);
      if (keep_keys) out.keys.reserve(bound);
      out.lengths.reserve(last - c * kTraversalChunk);
      std::size_t walked = 0;  // the chunk's incidences so far
      for (std::size_t r = c * kTraversalChunk; r < last; ++r) {
        if (keys_of != nullptr) {
          (*keys_of)(r, keys);
        } else {
          grid_.ray_keys(rays[r].origin, rays[r].end, keys);
          if (keep_) drop_unwanted_tiles(keys);
        }
        if (keep_keys) out.keys.insert(out.keys.end(), keys.begin(), keys.end());
        out.lengths.push_back(static_cast<std::uint32_t>(keys.size()));
        for (const VoxelKey& k : keys) {
          const std::uint32_t slot = map_.bricks.lookup(k, cache);
          if (slot != BrickMap::kNoSlot) {
            if (numbered)
              ++out.part_counts[part_of(slot)].n;
            else
              add_to_run(out, part_of(slot), slot, static_cast<std::uint32_t>(r), false);
          } else {
            // A chunk in new ground misses most of its incidences: room for the rest.
            if (out.missed.empty() && bound > walked) out.missed.reserve(bound - walked);
            // Numbered: where its slot goes in the chunk's list; on the map: its ray.
            out.missed.push_back({static_cast<std::uint32_t>(numbered ? out.slots.size() : r), k});
            const BrickMap::BrickKey b = BrickMap::brick_key(k);
            if (out.missing_bricks.empty() || out.missing_bricks.back() != b)
              out.missing_bricks.push_back(b);
          }
          if (numbered) out.slots.push_back(slot);
          ++walked;
        }
      }
    }
  });
  // Tiles on disk that the batch reaches are read before any brick is made there.
  if (map_.store->has_tiles_on_disk())
    for (std::size_t c = 0; c < chunks; ++c)
      map_.store->load_tiles_of(chunks_[c].missing_bricks, map_.bricks);
  // New bricks, serially in ray order (the map's layout does not depend on threads), one
  // reservation per brick a ray enters; then the missed incidences' slots, in parallel.
  chunk_first_.assign(chunks + 1, 0);
  bool any_miss = false;
  for (std::size_t c = 0; c < chunks; ++c) {
    for (const BrickMap::BrickKey b : chunks_[c].missing_bricks) map_.bricks.reserve_brick(b);
    any_miss |= !chunks_[c].missed.empty();
    chunk_first_[c + 1] = chunk_first_[c] + chunks_[c].slots.size();
  }
  // On the map, a chunk's run of a partition gets its missed incidences after the found
  // ones: all of one voxel's incidences in a batch are found, or all missed (the map does not
  // change while the batch is walked), so each voxel still meets its rays in order.
  if (any_miss)
    tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
      Chunk& chunk = chunks_[c];
      BrickMap::LookupCache cache;
      for (const auto& [at, key] : chunk.missed) {
        const std::uint32_t slot = map_.bricks.lookup(key, cache);
        if (numbered) {
          chunk.slots[at] = slot;
          ++chunk.part_counts[part_of(slot)].n;
        } else {
          add_to_run(chunk, part_of(slot), slot, at, /*surely_new=*/true);
        }
      }
    });
  if (!numbered && parts_ > 1) claim_pending(chunks);
  ray_first_.resize(rays.size() + 1);
  ray_first_[0] = 0;
  std::size_t r = 0;
  for (std::size_t c = 0; c < chunks; ++c)
    for (const std::uint32_t length : chunks_[c].lengths) {
      ray_first_[r + 1] = ray_first_[r] + length;
      ++r;
    }
  if (evidence_ != nullptr) count_columns(rays);
  if (!numbered) {
    collect_runs(chunks);
    return;
  }
  const std::size_t slots = map_.bricks.slots();
  if (seen_.size() < slots / 64) seen_.resize(slots / 64, 0);
  if (parts_ == 1) {
    global_slots_.resize(chunk_first_[chunks]);
    for (std::size_t c = 0; c < chunks; ++c)
      std::copy(chunks_[c].slots.begin(), chunks_[c].slots.end(),
                global_slots_.begin() + static_cast<std::ptrdiff_t>(chunk_first_[c]));
    bin_first_.clear();
  } else {
    global_slots_.clear();
    bin_incidences(chunks);
  }
  number_distinct();
}

void BatchBuilder::put_back_values() {
  const std::span<float> values = map_.bricks.values();
  tbb::parallel_for(std::size_t{0}, globals_.size(),
                    [&](std::size_t u) { values[globals_[u]] = beliefs_[u]; });
}

void BatchBuilder::release_lists() {
  chunks_ = {};
  global_slots_ = {};
  local_slots_ = {};
  part_lists_ = {};
  part_beliefs_ = {};
  globals_ = {};
  beliefs_ = {};
  bin_slots_ = {};
  bin_index_ = {};
}

void BatchBuilder::add_to_run(Chunk& chunk, std::size_t part, std::uint32_t slot, std::uint32_t ray,
                              bool surely_new) {
  if (parts_ == 1) {
    claim(slot, chunk.made, chunk.last_brick);
  } else {
    if (slot / BrickMap::kBrickVoxels != chunk.last_brick) {
      chunk.last_brick = slot / BrickMap::kBrickVoxels;
      map_.bricks.mark_used_shared(slot, batch_);
    }
    if (surely_new || !map_.bricks.claimed(slot)) chunk.runs[part].claims.push_back(slot);
  }
  chunk.runs[part].slots.push_back(slot);
  chunk.runs[part].rays.push_back(ray);
}

void BatchBuilder::claim_pending(std::size_t chunks) {
  std::vector<ClaimCount> made(parts_);
  tbb::parallel_for(std::size_t{0}, parts_, [&](std::size_t t) {
    std::uint32_t last_brick = BrickMap::kNoSlot;
    ClaimCount mine;  // on the worker's stack: the workers' counts share a cache line
    for (std::size_t c = 0; c < chunks; ++c)
      for (const std::uint32_t s : chunks_[c].runs[t].claims) claim(s, mine, last_brick);
    made[t] = mine;
  });
  for (const ClaimCount& n : made) add_claims(n);
}

void BatchBuilder::collect_runs(std::size_t chunks) {
  runs_.clear();
  for (std::size_t c = 0; c < chunks; ++c) {
    const Chunk& chunk = chunks_[c];
    for (std::size_t t = 0; t < parts_; ++t)
      runs_.push_back({chunk.runs[t].slots, chunk.runs[t].rays});
    add_claims(chunk.made);
  }
}

void BatchBuilder::drop_unwanted_tiles(std::vector<VoxelKey>& keys) const {
  // Consecutive voxels mostly share a tile.
  TileId last{~0u, ~0u};
  bool owned = false;
  std::erase_if(keys, [&](const VoxelKey& k) {
    const TileId t = TileSharding::tile_of_key(k);
    if (!(t == last)) {
      last = t;
      owned = keep_(t);
    }
    return !owned;
  });
}

void BatchBuilder::bin_incidences(std::size_t chunks) {
  const std::size_t parts = parts_;
  const kernels::VoxelSlotOwner part_of(parts);
  bin_offset_.assign(chunks * parts, 0);
  bin_first_.assign(parts + 1, 0);
  std::uint32_t running = 0;
  for (std::size_t t = 0; t < parts; ++t) {
    bin_first_[t] = running;
    for (std::size_t c = 0; c < chunks; ++c) {
      bin_offset_[c * parts + t] = running;
      running += chunks_[c].part_counts[t].n;
    }
  }
  bin_first_[parts] = running;
  bin_slots_.resize(running);
  bin_index_.resize(running);
  tbb::parallel_for(std::size_t{0}, chunks, [&](std::size_t c) {
    // A copy of the chunk's cursors: neighbouring chunks' cursors share cache lines.
    const auto mine = bin_offset_.begin() + static_cast<std::ptrdiff_t>(c * parts);
    std::vector<std::uint32_t> next(mine, mine + static_cast<std::ptrdiff_t>(parts));
    const Chunk& chunk = chunks_[c];
    auto incidence = static_cast<std::uint32_t>(chunk_first_[c]);
    for (const std::uint32_t slot : chunk.slots) {
      const std::uint32_t at = next[part_of(slot)]++;
      bin_slots_[at] = slot;
      bin_index_[at] = incidence++;
    }
  });
}

template <class F>
void BatchBuilder::each_partition(F&& f) {
  if (parts_ == 1) {
    f(std::size_t{0}, std::span<const std::uint32_t>(global_slots_),
      static_cast<const std::uint32_t*>(nullptr));
    return;
  }
  tbb::parallel_for(std::size_t{0}, parts_, [&](std::size_t t) {
    const std::uint32_t first = bin_first_[t], count = bin_first_[t + 1] - first;
    f(t, std::span<const std::uint32_t>(bin_slots_).subspan(first, count),
      bin_index_.empty() ? nullptr : bin_index_.data() + first);
  });
}

void BatchBuilder::claim(std::uint32_t s, ClaimCount& made, std::uint32_t& last_brick) {
  if (s / BrickMap::kBrickVoxels != last_brick) {
    last_brick = s / BrickMap::kBrickVoxels;
    map_.bricks.mark_used(s, batch_);
  }
  const unsigned r = map_.bricks.claim_touched(s, initial_);
  made.known += r & 1u;
  made.touched += r >> 1;
}

void BatchBuilder::number_distinct() {
  const std::size_t parts = parts_;
  if (part_lists_.size() < parts) part_lists_.resize(parts);
  if (part_beliefs_.size() < parts) part_beliefs_.resize(parts);
  // A voxel's batch number is kept in its own value while the batch is numbered (its value
  // moves to the partition's beliefs first): a per-slot array of numbers as large as the map
  // was the largest allocation of a city-scale noisy-OR run (4 bytes per slot, every page
  // touched).
  const std::span<float> values = map_.bricks.values();
  std::vector<ClaimCount> made(parts);
  // Each partition numbers its voxels in the order the incidences meet them, writing each
  // incidence's (partition, number); the partitions' bases are added once all are counted.
  int shift = 0;
  while ((std::size_t{1} << shift) < parts) ++shift;
  const int index_bits = 32 - shift;
  local_slots_.resize(incidences());
  each_partition(
      [&](std::size_t t, std::span<const std::uint32_t> slots, const std::uint32_t* position) {
        // The list and the counts on this worker's stack while it works: the partitions'
        // vectors and counters sit side by side, and writing them in place (a push_back and a
        // count per new voxel, on every worker) made this 3x slower on 2 threads than on 1.
        std::vector<std::uint32_t> list = std::move(part_lists_[t]);
        std::vector<float> before = std::move(part_beliefs_[t]);
        ClaimCount mine;
        std::uint32_t last_brick = BrickMap::kNoSlot;
        list.clear();
        before.clear();
        const std::uint32_t tag = shift ? static_cast<std::uint32_t>(t) << index_bits : 0;
        for (std::size_t k = 0; k < slots.size(); ++k) {
          const std::uint32_t s = slots[k];
          if (!BrickMap::test_and_set(seen_, s)) {
            claim(s, mine, last_brick);
            before.push_back(values[s]);
            const auto number = static_cast<std::uint32_t>(list.size());
            std::memcpy(&values[s], &number, sizeof number);
            list.push_back(s);
          }
          std::uint32_t number;
          std::memcpy(&number, &values[s], sizeof number);
          local_slots_[position != nullptr ? position[k] : k] = tag | number;
        }
        part_lists_[t] = std::move(list);
        part_beliefs_[t] = std::move(before);
        made[t] = mine;
      });
  std::vector<std::size_t> base(parts + 1, 0);
  bool too_many = false;
  for (std::size_t t = 0; t < parts; ++t) {
    too_many |= (part_lists_[t].size() >> index_bits) != 0;
    base[t + 1] = base[t] + part_lists_[t].size();
    add_claims(made[t]);
  }
  globals_.resize(base[parts]);
  beliefs_.resize(base[parts]);
  tbb::parallel_for(std::size_t{0}, parts, [&](std::size_t t) {
    std::copy(part_lists_[t].begin(), part_lists_[t].end(), globals_.begin() + base[t]);
    std::copy(part_beliefs_[t].begin(), part_beliefs_[t].end(), beliefs_.begin() + base[t]);
    for (const std::uint32_t s : part_lists_[t]) seen_[s >> 6] &= ~(std::uint64_t{1} << (s & 63));
  });
  if (too_many) {
    put_back_values();  // the voxels get their values back before the batch is refused
    fail("a batch of rays crosses more voxels than 32-bit batch numbering allows");
  }
  if (shift == 0) return;
  const std::uint32_t mask = (std::uint32_t{1} << index_bits) - 1;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, local_slots_.size(), 1 << 14),
                    [&](const tbb::blocked_range<std::size_t>& range) {
                      for (std::size_t i = range.begin(); i != range.end(); ++i) {
                        const std::uint32_t v = local_slots_[i];
                        local_slots_[i] =
                            static_cast<std::uint32_t>(base[v >> index_bits]) + (v & mask);
                      }
                    });
}

void BatchBuilder::count_columns(std::span<const VoxelRay> rays) {
  ColumnEvidence& e = *evidence_;
  std::size_t r = 0;
  for (const Chunk& chunk : chunks_) {
    if (r >= rays.size()) break;
    std::size_t k = 0;
    for (const std::uint32_t length : chunk.lengths) {
      const bool los = rays[r].log_ratio >= 0.0f;
      bool first = true;
      VoxelKey previous;
      for (std::uint32_t i = 0; i < length; ++i) {
        const VoxelKey& key = chunk.keys[k + i];
        if (!first && key.x == previous.x && key.y == previous.y) continue;
        first = false;
        previous = key;
        e.count(key, los);
      }
      k += length;
      ++r;
    }
  }
}

}  // namespace umbra::voxel

#include "voxel/accumulate.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>

#include "core/default_init_allocator.hpp"
#include "core/elapsed.hpp"
#include "core/error.hpp"
#include "core/progress.hpp"
#include "kernels/host_workers.hpp"
#include "kernels/voxel_common.h"
#include "voxel/tile_groups.hpp"

namespace umbra::voxel {
namespace {

using Clock = SteadyClock;

constexpr std::size_t kTraversalChunk = 256;  // rays per parallel traversal task

// Returns the allocator's free pages to the system: between the tile groups of a batch, what
// one group's lists freed would otherwise stay resident beside the next group's bricks.
void give_back_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

// At most the incidences of rays [first, last): the DDA crosses at most a ray's Manhattan length
// in voxels plus one voxel per axis.
std::size_t incidence_bound(std::span<const VoxelRay> rays, std::size_t first, std::size_t last,
                            double resolution) {
  double bound = 0;
  for (std::size_t r = first; r < last; ++r) bound += ray_voxel_bound(rays[r], resolution);
  return static_cast<std::size_t>(bound) + 1;
}

// A batch of rays traversed, in parallel: each ray's voxels (OctoMap's DDA) and their map slots
// (bricks created in ray order, so the map's layout does not depend on threads), each voxel made
// known and touched. Then either the batch's own numbering of its distinct voxels, from the
// incidences binned by the partition of bricks owning their voxel (kernels::VoxelSlotOwner: a
// brick's voxels, bits and words belong to one partition), in batch order; or, on the map's own
// slots, each chunk's incidences split by partition as the rays are walked (runs). The result is
// the same at any thread count.
class BatchBuilder {
 public:
  BatchBuilder(VoxelMap& map, float initial) : map_(map), grid_(map.grid()), initial_(initial) {}
  // Rays through each column are counted into `evidence` (none: not counted).
  void count_evidence(ColumnEvidence* evidence) { evidence_ = evidence; }
  // The batch's bricks are stamped with `batch` (least recently used tiles page out first).
  void stamp(std::uint32_t batch) { batch_ = batch; }
  // Only the voxels of the tiles keep() wants are kept (a rank's share of a map split over
  // ranks, or a tile group's part of a batch); empty: every voxel.
  void keep_only(std::function<bool(TileId)> keep) { keep_ = std::move(keep); }

  // `numbered`: number the batch's distinct voxels (batch()); else split each chunk's incidences
  // by partition as they are walked (map_batch(), on the map's own slots).
  void build(std::span<const VoxelRay> rays, bool numbered = true) {
    const std::size_t chunks = (rays.size() + kTraversalChunk - 1) / kTraversalChunk;
    if (chunks_.size() < chunks) chunks_.resize(chunks);
    // One worker takes the incidences in batch order; several take theirs from bins or runs.
    parts_ = kernels::host_worker_count();
    const kernels::VoxelSlotOwner part_of(parts_);
    const bool keep_keys = evidence_ != nullptr;
    // Traversal and lookup of existing bricks: the found slots counted per partition (numbered)
    // or added to their partition's run.
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, chunks, 1),
        [&](const tbb::blocked_range<std::size_t>& range) {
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
            // tiles' voxels are kept: the whole rays' bound would then be mostly unused.
            const std::size_t bound =
                keep_ ? 0 : incidence_bound(rays, c * kTraversalChunk, last, grid_.resolution());
            if (numbered)
              out.slots.reserve(bound);
            else
              out.clear_runs(parts_, bound / parts_ + kTraversalChunk);
            if (keep_keys) out.keys.reserve(bound);
            out.lengths.reserve(last - c * kTraversalChunk);
            std::size_t walked = 0;  // the chunk's incidences so far
            for (std::size_t r = c * kTraversalChunk; r < last; ++r) {
              grid_.ray_keys(rays[r].origin, rays[r].end, keys);
              if (keep_) drop_unwanted_tiles(keys);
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
                  out.missed.push_back(
                      {static_cast<std::uint32_t>(numbered ? out.slots.size() : r), k});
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
  // The batch on the map's own slots: each chunk's incidences split by worker (runs; the per-ray
  // list is left empty).
  kernels::VoxelRayBatch map_batch() const { return {ray_first_, {}, {}, runs_, parts_}; }
  // Ray-voxel incidences in the batch.
  std::size_t incidences() const { return ray_first_.empty() ? 0 : ray_first_.back(); }

  // The batch in its own numbering (with several workers, each one's voxels numbered in a range
  // of their own, and the incidences binned by worker).
  kernels::VoxelRayBatch batch() const {
    if (parts_ == 1) return {ray_first_, local_slots_};
    return {ray_first_, local_slots_, {bin_first_, bin_index_}};
  }
  // The map slot of each batch slot.
  std::span<const std::uint32_t> globals() const { return globals_; }
  // The value of each batch slot's voxel before the batch. Until the batch's values are written
  // back (every global slot's), the map holds batch numbers in their place (number_distinct).
  std::vector<float>& beliefs() { return beliefs_; }
  // Writes beliefs() over the batch numbers in the map: the batch's result once a kernel has
  // updated them, or, on a failure, the values they had (as far as a kernel got in place).
  void put_back_values() {
    const std::span<float> values = map_.bricks.values();
    tbb::parallel_for(std::size_t{0}, globals_.size(),
                      [&](std::size_t u) { values[globals_[u]] = beliefs_[u]; });
  }
  std::uint64_t newly_touched() const { return newly_touched_; }
  // Gives back the memory of the batch's lists, once its values are written back: built tile
  // group by tile group, the lists of different groups' chunks would otherwise each keep the
  // largest size they ever had, more than any one group needs.
  void release_lists() {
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

 private:
  // Voxels a batch's claims made known, and made touched.
  struct ClaimCount {
    std::size_t known = 0, touched = 0;
  };
  void add_claims(const ClaimCount& n) {
    map_.bricks.add_known(n.known);
    newly_touched_ += n.touched;
  }
  struct Missed {
    std::uint32_t at;  // numbered: the incidence's place in the chunk's `slots`; else its ray
    VoxelKey key;
  };
  // What the walk writes per incidence (vector ends, counts) sits on cache lines of its own:
  // chunks are walked on any worker, and each chunk's small per-partition arrays were allocated
  // side by side in one batch, walked by different workers in the next.
  static constexpr std::size_t kLine = 64;
  struct alignas(kLine) PartitionCount {
    std::uint32_t n = 0;
  };
  // On the map's own slots: a partition's incidences of the chunk (slots and rays: the run)
  // and, with several workers, the slots of its run that claim() may change.
  struct alignas(kLine) PartitionRun {
    std::vector<std::uint32_t> slots, rays, claims;
  };
  struct alignas(kLine) Chunk {
    std::vector<VoxelKey> keys;  // only when counting evidence
    std::vector<std::uint32_t> lengths;
    std::vector<std::uint32_t> slots;                // numbered: per incidence
    std::vector<PartitionCount> part_counts;         // numbered: incidences per partition
    std::vector<PartitionRun> runs;                  // on the map's own slots
    std::vector<Missed> missed;                      // incidences of bricks not yet made
    std::vector<BrickMap::BrickKey> missing_bricks;  // in ray order, consecutive ones once
    std::uint32_t last_brick = BrickMap::kNoSlot;    // the brick claimed last (mark_used)
    ClaimCount made;                                 // what the walk's claims changed

    void clear_runs(std::size_t parts, std::size_t room) {
      runs.resize(parts);
      for (PartitionRun& run : runs) {
        run.slots.clear();
        run.rays.clear();
        run.claims.clear();
        if (parts > 1) run.claims.reserve(room);  // one worker claims in the walk
        run.slots.reserve(room);
        run.rays.reserve(room);
      }
      last_brick = BrickMap::kNoSlot;
    }
  };

  // An incidence on the map's own slots, added to the run of the partition owning it, its voxel
  // made known and touched (claim). With several workers that is left to the partition
  // (claim_pending): chunks on both threads cross the same bricks, and new bricks are mostly
  // made by one chunk each, so it would take atomic claims that contend. The walk only reads the
  // bits (nothing writes them while it runs) and stamps the brick as used in this batch.
  void add_to_run(Chunk& chunk, std::size_t part, std::uint32_t slot, std::uint32_t ray,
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

  // Each partition's pending claims, by the partition.
  void claim_pending(std::size_t chunks) {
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

  // The chunks' runs in one list (chunk-major), and what the walk's claims made known and
  // touched.
  void collect_runs(std::size_t chunks) {
    runs_.clear();
    for (std::size_t c = 0; c < chunks; ++c) {
      const Chunk& chunk = chunks_[c];
      for (std::size_t t = 0; t < parts_; ++t)
        runs_.push_back({chunk.runs[t].slots, chunk.runs[t].rays});
      add_claims(chunk.made);
    }
  }

  void drop_unwanted_tiles(std::vector<VoxelKey>& keys) const {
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

  // The partition owning a slot: runs of 64 bricks, so that partitions share no cache lines of
  // the per-brick and per-voxel arrays.
  static_assert(BrickMap::kBrickVoxels * 64 == 1 << 15, "kernels::VoxelSlotOwner's runs");

  // The incidences grouped by partition (bin_first_), in batch order within each: their slots
  // and their positions in the batch. From the chunks' counts per partition, scattered by chunks
  // in parallel.
  void bin_incidences(std::size_t chunks) {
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

  // f(partition, slots of its incidences, their positions in the batch (null: the k-th is the
  // batch's k-th)), for every partition in parallel.
  template <class F>
  void each_partition(F&& f) {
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

  // Makes the incidence's voxel known and marks it touched, counting what changed in `made`, and
  // its brick used by this batch (`last_brick`: the brick marked last, consecutive voxels share
  // it).
  void claim(std::uint32_t s, ClaimCount& made, std::uint32_t& last_brick) {
    if (s / BrickMap::kBrickVoxels != last_brick) {
      last_brick = s / BrickMap::kBrickVoxels;
      map_.bricks.mark_used(s, batch_);
    }
    const unsigned r = map_.bricks.claim_touched(s, initial_);
    made.known += r & 1u;
    made.touched += r >> 1;
  }

  void number_distinct() {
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

  // Each ray once per column it passes through (consecutive voxels of one column count once).
  void count_columns(std::span<const VoxelRay> rays) {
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

  VoxelMap& map_;
  OctomapGrid grid_;
  float initial_;
  ColumnEvidence* evidence_ = nullptr;
  std::function<bool(TileId)> keep_;
  std::vector<Chunk> chunks_;
  std::vector<std::size_t> chunk_first_;
  // Per incidence, each element written once per batch by the parallel steps: grown unwritten
  // (DefaultInitAllocator), so that their pages are first touched there, not zeroed serially.
  using IncidenceArray = std::vector<std::uint32_t, DefaultInitAllocator<std::uint32_t>>;
  std::vector<std::uint32_t> ray_first_, globals_;
  IncidenceArray global_slots_, local_slots_;
  std::vector<std::vector<std::uint32_t>> part_lists_;
  std::vector<std::vector<float>> part_beliefs_;
  std::vector<float> beliefs_;
  // The incidences binned by partition (bin_incidences); bin_offset_ per chunk and partition.
  std::vector<std::uint32_t> bin_first_, bin_offset_;
  IncidenceArray bin_slots_, bin_index_;
  std::vector<kernels::VoxelIncidenceRun> runs_;  // on the map: chunk c's of partition t at c·P+t
  std::size_t parts_ = 1;                         // workers sharing this batch
  std::vector<std::uint64_t> seen_;               // per map slot: in this batch
  std::uint32_t batch_ = 0;
  std::uint64_t newly_touched_ = 0;
};

// Puts a batch's values back into the map (BatchBuilder::put_back_values) unless dismissed: a
// kernel that throws leaves every voxel a log-odds (as before the batch, or as far as an
// in-place kernel got), never a batch number.
class RestoreOnThrow {
 public:
  explicit RestoreOnThrow(BatchBuilder& builder) : builder_(builder) {}
  RestoreOnThrow(const RestoreOnThrow&) = delete;
  RestoreOnThrow& operator=(const RestoreOnThrow&) = delete;
  ~RestoreOnThrow() {
    if (!dismissed_) builder_.put_back_values();
  }
  void dismiss() { dismissed_ = true; }

 private:
  BatchBuilder& builder_;
  bool dismissed_ = false;
};

}  // namespace

float octomap_ray_update(const VoxelRay& ray, const UpdateSettings& s) {
  const OctomapParameters& p = s.octomap;
  if (!s.soft) return (ray.log_ratio >= 0.0f ? p.miss : p.hit) * ray.weight;
  const float los = 1.0f / (1.0f + std::exp(-ray.log_ratio));
  return (los * p.miss + (1.0f - los) * p.hit) * ray.weight;
}

void UpdateSettings::validate() const {
  if (passes < 1 || passes > 100) fail("--passes {} must be 1..100", passes);
  if (!(prior_occupancy > 0.0 && prior_occupancy < 0.5))
    fail("--prior {:g} must be in (0, 0.5): the occupancy of a voxel no ray has crossed",
         prior_occupancy);
  if (!(noisy_or_clamp >= 1.0 && noisy_or_clamp <= 15.0))
    fail("the noisy-or clamp {:g} must be 1..15 log-odds", noisy_or_clamp);
  if (-std::log(prior_occupancy / (1 - prior_occupancy)) > noisy_or_clamp)
    fail("--prior {:g} lies below the clamping (log-odds -{:g})", prior_occupancy, noisy_or_clamp);
  if (batch_rays < 1) fail("the ray batch must hold at least one ray");
}

float UpdateSettings::initial_log_odds() const {
  return rule == UpdateRule::octomap
             ? 0.0f
             : static_cast<float>(std::log(prior_occupancy / (1.0 - prior_occupancy)));
}

void ColumnEvidence::reset(const VoxelMap& map) {
  first = map.min_key();
  const VoxelKey last = map.max_key();
  const double columns = (double(last.x) - first.x + 1) * (double(last.y) - first.y + 1);
  if (columns > 4e8)
    fail(
        "voxel: the height raster would have {:.3g} columns ({} x {} voxels of {:g} m); use "
        "coarser voxels or a smaller box",
        columns, last.x - first.x + 1, last.y - first.y + 1, map.volume.resolution);
  width = last.x - first.x + 1;
  height = last.y - first.y + 1;
  const auto n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  rays.assign(n, 0);
  los.assign(n, 0);
  blocked.assign(n, 0);
}

void UpdateStats::add(const UpdateStats& o) {
  rays += o.rays;
  voxel_updates += o.voxel_updates;
  voxels_touched += o.voxels_touched;
  passes = std::max(passes, o.passes);
  traverse_seconds += o.traverse_seconds;
  kernel_seconds += o.kernel_seconds;
  apply_seconds += o.apply_seconds;
  tile_group_builds += o.tile_group_builds;
  most_tile_groups = std::max(most_tile_groups, o.most_tile_groups);
}

UpdateStats accumulate_rays(VoxelMap& map, std::span<const VoxelRay> rays,
                            const UpdateSettings& settings, kernels::VoxelRayKernel& kernel,
                            ColumnEvidence* evidence, Progress* progress, const RankShare* share) {
  settings.validate();
  map.rule = settings.rule;
  if (settings.rule == UpdateRule::octomap) {
    map.clamp_min = settings.octomap.clamp_min;
    map.clamp_max = settings.octomap.clamp_max;
  } else {
    map.clamp_min = static_cast<float>(-settings.noisy_or_clamp);
    map.clamp_max = static_cast<float>(settings.noisy_or_clamp);
  }
  UpdateStats stats;
  stats.rays = rays.size();
  const bool noisy = settings.rule == UpdateRule::noisy_or;
  const int passes = noisy ? settings.passes : 1;
  stats.passes = passes;
  // Each of P passes carries 1/P of every ray's evidence: the evidence counts once in all.
  const float pass_weight = 1.0f / static_cast<float>(passes);
  // Per batch.
  std::vector<float> update, ratio_minus_one, weight;
  std::vector<std::int64_t> local_delta;
  std::vector<std::uint64_t> batch_sums;

  BatchBuilder builder(map, settings.initial_log_odds());
  // Split over ranks, this rank's tiles only.
  std::function<bool(TileId)> rank_tiles;
  if (share != nullptr) rank_tiles = [tiles = share->tiles](TileId t) { return tiles->owns(t); };
  builder.keep_only(rank_tiles);
  // Noisy-OR: each ray's inputs, and the deltas of the batch's voxels (zeroed, then summed by
  // the kernel, then added to the beliefs the next batch sees).
  const auto noisy_inputs = [&](std::span<const VoxelRay> batch_rays) {
    ratio_minus_one.resize(batch_rays.size());
    weight.resize(batch_rays.size());
    for (std::size_t r = 0; r < batch_rays.size(); ++r) {
      ratio_minus_one[r] =
          static_cast<float>(std::exp(static_cast<double>(batch_rays[r].log_ratio)) - 1.0);
      weight[r] = batch_rays[r].weight * pass_weight;
    }
    return kernels::NoisyOrRays{ratio_minus_one, weight};
  };
  const auto zero_deltas = [&] {
    local_delta.resize(builder.globals().size());
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, local_delta.size(), 1 << 16),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        std::fill(local_delta.begin() + static_cast<std::ptrdiff_t>(range.begin()),
                                  local_delta.begin() + static_cast<std::ptrdiff_t>(range.end()),
                                  std::int64_t{0});
                      });
  };
  const auto apply_deltas = [&] {
    const auto globals = builder.globals();
    const std::vector<float>& belief = builder.beliefs();
    const std::span<float> values = map.bricks.values();
    const double lo = map.clamp_min, hi = map.clamp_max;
    tbb::parallel_for(std::size_t{0}, globals.size(), [&](std::size_t u) {
      const double v = static_cast<double>(belief[u]) +
                       static_cast<double>(local_delta[u]) / static_cast<double>(kVoxelFixedOne);
      values[globals[u]] = static_cast<float>(std::clamp(v, lo, hi));
    });
  };
  // Noisy-OR over a map larger than the budget: the batch tile group by tile group
  // (voxel/tile_groups.hpp), every ray's sum gathered over the groups (and, split over ranks,
  // completed with the other ranks' parts by `complete_sums`), then each group's deltas.
  std::vector<std::uint64_t> whole_sums;
  std::vector<std::vector<std::uint32_t>> group_picks;  // each group's rays, for both halves
  std::vector<VoxelRay> group_rays;
  const auto by_tile_groups =
      [&](const TileGroups& groups, std::span<const VoxelRay> batch_rays, bool count_evidence,
          const std::function<void(std::span<std::uint64_t>)>& complete_sums) {
        const std::size_t budget = map.store->budget_bytes();
        whole_sums.assign(batch_rays.size(), 0);
        group_picks.resize(groups.size());
        for (std::size_t g = 0; g < groups.size(); ++g)
          groups.rays_of(g, batch_rays, group_picks[g]);
        for (int half = 0; half < 2; ++half) {
          if (half == 1 && complete_sums) complete_sums(whole_sums);
          for (std::size_t k = 0; k < groups.size(); ++k) {
            // The second half walks the groups back: the last group's tiles are still in memory.
            const std::size_t g = half == 0 ? k : groups.size() - 1 - k;
            const std::vector<std::uint32_t>& picked = group_picks[g];
            if (picked.empty()) continue;
            group_rays.resize(picked.size());
            for (std::size_t j = 0; j < picked.size(); ++j) group_rays[j] = batch_rays[picked[j]];
            const auto in_group = [&groups, g, &rank_tiles](TileId t) {
              return groups.contains(g, t) && (!rank_tiles || rank_tiles(t));
            };
            map.store->make_room(map.bricks, budget - std::min(budget, groups.estimated_bytes(g)),
                                 in_group);
            builder.stamp(map.store->next_batch());
            builder.keep_only(in_group);
            builder.count_evidence(half == 0 && count_evidence ? evidence : nullptr);
            auto t = Clock::now();
            builder.build(group_rays);
            stats.traverse_seconds += seconds_since(t);
            map.store->after_group(map.bricks);
            ++stats.tile_group_builds;
            RestoreOnThrow restore(builder);
            t = Clock::now();
            if (half == 1) zero_deltas();
            // First half: this group's part of each ray's sum; second: the whole ray's sum back.
            const kernels::RaySumExchange exchange = [&](std::span<std::uint32_t> sums) {
              for (std::size_t j = 0; j < sums.size(); ++j) {
                std::uint64_t& whole = whole_sums[picked[j]];
                if (half == 0)
                  whole += sums[j];
                else
                  sums[j] =
                      static_cast<std::uint32_t>(std::min<std::uint64_t>(whole, kVoxelRaySumCap));
              }
              return half == 1;
            };
            kernel.noisy_or(
                builder.batch(), noisy_inputs(group_rays), builder.beliefs(),
                half == 1 ? std::span<std::int64_t>(local_delta) : std::span<std::int64_t>(),
                &exchange);
            stats.kernel_seconds += seconds_since(t);
            t = Clock::now();
            if (half == 0) {
              builder.put_back_values();  // nothing changed: the first half gathers sums
            } else {
              stats.voxel_updates += builder.batch().slots.size();
              apply_deltas();
            }
            restore.dismiss();
            builder.release_lists();
            give_back_free_memory();
            stats.apply_seconds += seconds_since(t);
          }
        }
        builder.keep_only(rank_tiles);
        stats.most_tile_groups = std::max(stats.most_tile_groups, groups.size());
      };
  // The run's batches (all ranks' rays), each this rank's rays [held_first, held_end) of it.
  const std::uint64_t total = share != nullptr ? share->total_rays : rays.size();
  for (int pass = 0; pass < passes; ++pass) {
    builder.count_evidence(pass == 0 ? evidence : nullptr);
    std::size_t held_end = 0;
    for (std::uint64_t first = 0; first < total; first += settings.batch_rays) {
      const std::uint64_t last = std::min<std::uint64_t>(total, first + settings.batch_rays);
      const std::size_t held_first = held_end;
      if (share == nullptr)
        held_end = static_cast<std::size_t>(last);
      else
        while (held_end < rays.size() && share->index[held_end] < last) ++held_end;
      const auto batch_rays = rays.subspan(held_first, held_end - held_first);
      // Completes this rank's sums of its held rays (32-bit from a kernel, 64-bit gathered over
      // tile groups) with the other ranks' parts of the same rays: the one collective of a
      // batch, which every rank calls once whether or not it goes by tile groups.
      const auto over_ranks = [&](auto sums) {
        using Sum = typename decltype(sums)::value_type;
        batch_sums.assign(static_cast<std::size_t>(last - first), 0);
        for (std::size_t j = 0; j < sums.size(); ++j)
          batch_sums[static_cast<std::size_t>(share->index[held_first + j] - first)] = sums[j];
        share->group->sum(batch_sums);
        for (std::size_t j = 0; j < sums.size(); ++j)
          sums[j] = static_cast<Sum>(std::min<std::uint64_t>(
              batch_sums[static_cast<std::size_t>(share->index[held_first + j] - first)],
              kVoxelRaySumCap));
      };
      const kernels::RaySumExchange exchange = [&](std::span<std::uint32_t> sums) {
        over_ranks(sums);
        return true;
      };
      const auto advance = [&] {
        if (progress != nullptr) progress->advance(last - first);
      };
      if (batch_rays.empty()) {
        if (noisy && share != nullptr) exchange({});
        advance();
        continue;
      }
      if (noisy && map.store->budget_bytes() > 0) {
        const TileGroups groups(map, map.store->tile_bytes(map.bricks), batch_rays, pass == 0,
                                map.store->budget_bytes() / 2, rank_tiles);
        if (groups.size() > 1) {
          std::function<void(std::span<std::uint64_t>)> other_ranks;
          if (share != nullptr)
            other_ranks = [&](std::span<std::uint64_t> sums) { over_ranks(sums); };
          by_tile_groups(groups, batch_rays, pass == 0, other_ranks);
          builder.count_evidence(pass == 0 ? evidence : nullptr);
          advance();
          continue;
        }
      }
      map.store->between_batches(map.bricks);
      builder.stamp(map.store->next_batch());
      auto t = Clock::now();
      // The octomap rule on a host kernel works on the map's own slots: no batch numbering.
      const bool on_map = !noisy && kernel.indexes_whole_map();
      builder.build(batch_rays, !on_map);
      stats.traverse_seconds += seconds_since(t);
      if (on_map) {
        stats.voxel_updates += builder.incidences();
        update.resize(batch_rays.size());
        for (std::size_t r = 0; r < batch_rays.size(); ++r)
          update[r] = octomap_ray_update(batch_rays[r], settings);
        t = Clock::now();
        kernel.octomap(builder.map_batch(), update, map.clamp_min, map.clamp_max,
                       map.bricks.values());
        stats.kernel_seconds += seconds_since(t);
        advance();
        continue;
      }
      const kernels::VoxelRayBatch batch = builder.batch();
      stats.voxel_updates += batch.slots.size();
      std::vector<float>& belief = builder.beliefs();
      // The map holds the batch's numbers in its voxels' values until they are written back.
      RestoreOnThrow restore(builder);

      t = Clock::now();
      if (noisy) {
        zero_deltas();
        kernel.noisy_or(batch, noisy_inputs(batch_rays), belief, local_delta,
                        share != nullptr ? &exchange : nullptr);
        stats.kernel_seconds += seconds_since(t);
        t = Clock::now();
        apply_deltas();
      } else {
        update.resize(batch_rays.size());
        for (std::size_t r = 0; r < batch_rays.size(); ++r)
          update[r] = octomap_ray_update(batch_rays[r], settings);
        kernel.octomap(batch, update, map.clamp_min, map.clamp_max, belief);
        stats.kernel_seconds += seconds_since(t);
        t = Clock::now();
        builder.put_back_values();  // the kernel updated the beliefs in place
      }
      restore.dismiss();
      stats.apply_seconds += seconds_since(t);
      advance();
    }
  }
  map.store->after_batches(map.bricks);
  stats.voxels_touched = builder.newly_touched();
  return stats;
}

}  // namespace umbra::voxel

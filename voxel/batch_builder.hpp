#pragma once
// Internal to voxel/: the batch a kernel updates, built from a span of rays (voxel/accumulate.cpp,
// voxel/noisy_or_batches.cpp).
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/default_init_allocator.hpp"
#include "kernels/voxel_ray_kernel.hpp"
#include "voxel/accumulate.hpp"
#include "voxel/brick_map.hpp"
#include "voxel/octomap_ray.hpp"
#include "voxel/ranks.hpp"
#include "voxel/rays.hpp"
#include "voxel/voxel_map.hpp"

namespace umbra::voxel {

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
  // ranks); empty: every voxel. Not applied to voxels a build's `keys_of` gives.
  void keep_only(std::function<bool(TileId)> keep) { keep_ = std::move(keep); }

  // The voxels of ray r of a build that the build keeps, in ray order, from a source that has
  // walked the rays before (voxel/noisy_or_batches.hpp: a tile group's pieces).
  using RayKeys = std::function<void(std::size_t r, std::vector<VoxelKey>& keys)>;

  // `numbered`: number the batch's distinct voxels (batch()); else split each chunk's incidences
  // by partition as they are walked (map_batch(), on the map's own slots). `keys_of` (null: each
  // ray walked here, then keep_only()'s filter) gives each ray's voxels.
  void build(std::span<const VoxelRay> rays, bool numbered = true,
             const RayKeys* keys_of = nullptr);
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
  void put_back_values();
  std::uint64_t newly_touched() const { return newly_touched_; }
  // Gives back the memory of the batch's lists, once its values are written back: built tile
  // group by tile group, the lists of different groups' chunks would otherwise each keep the
  // largest size they ever had, more than any one group needs.
  void release_lists();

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
                  bool surely_new);

  // Each partition's pending claims, by the partition.
  void claim_pending(std::size_t chunks);

  // The chunks' runs in one list (chunk-major), and what the walk's claims made known and
  // touched.
  void collect_runs(std::size_t chunks);

  void drop_unwanted_tiles(std::vector<VoxelKey>& keys) const;

  // The partition owning a slot: runs of 64 bricks, so that partitions share no cache lines of
  // the per-brick and per-voxel arrays.
  static_assert(BrickMap::kBrickVoxels * 64 == 1 << 15, "kernels::VoxelSlotOwner's runs");

  // The incidences grouped by partition (bin_first_), in batch order within each: their slots
  // and their positions in the batch. From the chunks' counts per partition, scattered by chunks
  // in parallel.
  void bin_incidences(std::size_t chunks);

  // f(partition, slots of its incidences, their positions in the batch (null: the k-th is the
  // batch's k-th)), for every partition in parallel.
  template <class F>
  void each_partition(F&& f);

  // Makes the incidence's voxel known and marks it touched, counting what changed in `made`, and
  // its brick used by this batch (`last_brick`: the brick marked last, consecutive voxels share
  // it).
  void claim(std::uint32_t s, ClaimCount& made, std::uint32_t& last_brick);

  // Numbers the batch's distinct voxels per partition (batch(), globals(), beliefs()), each made
  // known and touched.
  void number_distinct();

  // Each ray once per column it passes through (consecutive voxels of one column count once).
  void count_columns(std::span<const VoxelRay> rays);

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

}  // namespace umbra::voxel

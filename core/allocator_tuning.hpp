#pragma once
// Process-wide allocator settings for umbra's workload: large buffers (GeoTIFF blocks of a
// 360-band cube are 6 MB, DSM windows, ray tables) allocated and freed once per tile.

namespace umbra {

// glibc serves allocations above its mmap threshold with fresh mappings and returns freed heap
// tops above its trim threshold to the kernel. Both start at 128 KiB and only grow after a
// large mapping happens to be freed, so whether a run re-faults every tile's buffers depends on
// the order of its first allocations: a one-tile process of `umbra sem --plan` spent 3 s of
// 15 s in page faults where the whole-DSM run spent 0.4 s. Fixing the thresholds (32 MiB,
// glibc's ceiling, and 256 MiB) keeps those buffers in the heap for every run. No-op elsewhere.
void tune_allocator_for_tiles();

}  // namespace umbra

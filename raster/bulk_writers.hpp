#pragma once
// The GeoTIFF outputs of bulk SEM (cube and derived rasters), and a writer thread that encodes
// finished tiles while the kernel computes the next ones.
#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "raster/gdal_io.hpp"
#include "raster/sem_bulk.hpp"

namespace umbra::raster {

// One tile of every output, pixel-major (cube: azimuths fastest).
struct TileBuffers {
  std::int64_t row = 0, col = 0, width = 0, height = 0;
  std::vector<std::uint8_t> cube_u8;
  std::vector<float> cube_f32;
  std::array<std::vector<float>, 4> derived;  // svf, vsf, mean mask, open sky
  std::vector<float> visible;                 // count, GDOP, PDOP per pixel
};

enum DerivedIndex { kSvf = 0, kVsf = 1, kMeanMask = 2, kOpenSky = 3 };

class BulkWriters {
 public:
  BulkWriters(const Georef& georef, const kernels::SemSettings& settings,
              const BulkOutputs& outputs);
  bool has_cube() const { return cube_ != nullptr; }
  bool has_derived(int index) const { return derived_[index] != nullptr; }
  bool has_visible() const { return visible_ != nullptr; }
  void write(const TileBuffers& tile);
  void commit();

 private:
  bool float_cube_;
  std::unique_ptr<GeoTiffWriter> cube_;
  std::array<std::unique_ptr<GeoTiffWriter>, 4> derived_;
  std::unique_ptr<GeoTiffWriter> visible_;
};

// Runs BulkWriters::write on its own thread, at most two tiles behind; buffers are recycled so
// that a run touches fresh memory only for its first tiles. An error in the writer thread is
// rethrown by the next submit() or by finish().
class AsyncTileWriter {
 public:
  explicit AsyncTileWriter(BulkWriters& writers);
  ~AsyncTileWriter();
  TileBuffers acquire();
  void submit(TileBuffers&& tile);
  void finish();  // waits for every tile, then returns (or throws the writer's error)

 private:
  void run();
  void rethrow_locked();

  BulkWriters& writers_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<TileBuffers> pending_;
  std::vector<TileBuffers> free_;
  std::exception_ptr error_;
  bool closing_ = false;
  bool busy_ = false;
  std::thread thread_;
};

}  // namespace umbra::raster

#include "raster/bulk_writers.hpp"

#include <fmt/format.h>

#include <cmath>

#include "core/error.hpp"
#include "raster/sem_products.hpp"

namespace umbra::raster {
namespace {

std::string number_text(double value) {
  return std::isfinite(value) ? fmt::format("{:g}", value) : "inf";
}

}  // namespace

BulkWriters::BulkWriters(const Georef& g, const kernels::SemSettings& settings,
                         const BulkOutputs& outputs)
    : float_cube_(outputs.float_cube) {
  const int azimuths = settings.azimuth_count();
  auto describe = [&](GeoTiffWriter& w) {
    w.set_metadata(kMetaAzimuthStep, fmt::format("{:g}", settings.azimuth_step_deg));
    w.set_metadata(kMetaMaxDistance, number_text(settings.max_distance_m));
    w.set_metadata(kMetaObserverHeight, fmt::format("{:g}", settings.observer_height_m));
    w.set_metadata(kMetaMethod, std::string(kernels::to_string(settings.method)));
  };
  if (outputs.cube) {
    cube_ = std::make_unique<GeoTiffWriter>(
        *outputs.cube, g, azimuths, float_cube_ ? PixelType::float32 : PixelType::uint8,
        float_cube_ ? static_cast<double>(kFloatNodata) : kCubeNodata, outputs.compression);
    describe(*cube_);
    cube_->set_metadata(kMetaEncoding, float_cube_ ? kEncodingFloat : kEncodingUint8);
    for (int a = 0; a < azimuths; ++a)
      cube_->set_band_description(a + 1, fmt::format("azimuth {:g} deg", settings.azimuth_deg(a)));
  }
  const std::array<const std::optional<std::filesystem::path>*, 4> paths = {
      &outputs.svf, &outputs.vsf, &outputs.mean_mask, &outputs.open_sky};
  const std::array<std::string, 4> descriptions = {
      "sky-view factor 1 - mean sin^2(max(EL,0))", "visible-sky fraction 1 - mean sin(max(EL,0))",
      "mean elevation mask (deg)",
      fmt::format("share of azimuths with mask below {:g} deg", outputs.open_sky_cutoff_deg)};
  for (int i = 0; i < 4; ++i) {
    if (!*paths[i]) continue;
    derived_[i] =
        std::make_unique<GeoTiffWriter>(**paths[i], g, 1, PixelType::float32,
                                        static_cast<double>(kFloatNodata), outputs.compression);
    derived_[i]->set_band_description(1, descriptions[i]);
    describe(*derived_[i]);
  }
  if (outputs.visible) {
    if (outputs.sky.directions.empty()) fail("--visible-count: no epoch of satellite directions");
    visible_ =
        std::make_unique<GeoTiffWriter>(*outputs.visible, g, 3, PixelType::float32,
                                        static_cast<double>(kFloatNodata), outputs.compression);
    visible_->set_band_description(
        1, fmt::format("mean number of satellites above the mask and {:g} deg",
                       outputs.sky.cutoff_deg));
    visible_->set_band_description(2, "mean GDOP of the visible satellites (epochs with >= 4)");
    visible_->set_band_description(3, "mean PDOP of the visible satellites (epochs with >= 4)");
    visible_->set_metadata("UMBRA_VISIBLE_EPOCHS",
                           fmt::format("{}", outputs.sky.directions.size()));
    describe(*visible_);
  }
  if (!cube_ && !derived_[0] && !derived_[1] && !derived_[2] && !derived_[3] && !visible_)
    fail(
        "bulk SEM has no output: give -o CUBE.tif and/or --svf, --vsf, --mean-mask, --open-sky, "
        "--visible-count");
}

void BulkWriters::write(const TileBuffers& tile) {
  if (cube_)
    cube_->write_window(tile.row, tile.col, tile.width, tile.height,
                        float_cube_ ? static_cast<const void*>(tile.cube_f32.data())
                                    : static_cast<const void*>(tile.cube_u8.data()));
  for (int i = 0; i < 4; ++i)
    if (derived_[i])
      derived_[i]->write_window(tile.row, tile.col, tile.width, tile.height,
                                tile.derived[i].data());
  if (visible_)
    visible_->write_window(tile.row, tile.col, tile.width, tile.height, tile.visible.data());
}

void BulkWriters::commit() {
  if (cube_) cube_->commit();
  for (auto& d : derived_)
    if (d) d->commit();
  if (visible_) visible_->commit();
}

AsyncTileWriter::AsyncTileWriter(BulkWriters& writers)
    : writers_(writers), thread_([this] { run(); }) {}

AsyncTileWriter::~AsyncTileWriter() {
  {
    std::lock_guard lock(mutex_);
    closing_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

TileBuffers AsyncTileWriter::acquire() {
  std::lock_guard lock(mutex_);
  if (free_.empty()) return {};
  TileBuffers tile = std::move(free_.back());
  free_.pop_back();
  return tile;
}

void AsyncTileWriter::rethrow_locked() {
  if (error_) std::rethrow_exception(error_);
}

void AsyncTileWriter::submit(TileBuffers&& tile) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return pending_.size() < 2 || error_; });
  rethrow_locked();
  pending_.push_back(std::move(tile));
  changed_.notify_all();
}

void AsyncTileWriter::finish() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return (pending_.empty() && !busy_) || error_; });
  rethrow_locked();
}

void AsyncTileWriter::run() {
  std::unique_lock lock(mutex_);
  while (true) {
    changed_.wait(lock, [&] { return !pending_.empty() || closing_; });
    if (pending_.empty()) return;  // closing
    TileBuffers tile = std::move(pending_.front());
    pending_.pop_front();
    busy_ = true;
    lock.unlock();
    std::exception_ptr error;
    try {
      if (!error_) writers_.write(tile);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    busy_ = false;
    if (error) error_ = error;
    free_.push_back(std::move(tile));
    changed_.notify_all();
  }
}

}  // namespace umbra::raster

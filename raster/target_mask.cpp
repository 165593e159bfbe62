#include "raster/target_mask.hpp"

#include <gdal_alg.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <cmath>
#include <optional>

#include "core/error.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::raster {

struct TargetMask::Impl {
  enum class Kind { all, raster, vector } kind = Kind::all;
  std::filesystem::path path;
  Georef dsm;
  std::optional<RasterSource> raster;
  GDALDataset* vector = nullptr;
  ~Impl() {
    if (vector != nullptr) GDALClose(vector);
  }
};

TargetMask::TargetMask() : impl_(std::make_unique<Impl>()) {}
TargetMask::~TargetMask() = default;
TargetMask::TargetMask(TargetMask&&) noexcept = default;
TargetMask& TargetMask::operator=(TargetMask&&) noexcept = default;

TargetMask TargetMask::all() { return TargetMask(); }

TargetMask TargetMask::open(const std::filesystem::path& path, const Georef& dsm) {
  ensure_gdal_registered();
  TargetMask mask;
  mask.impl_->path = path;
  mask.impl_->dsm = dsm;
  if (!std::filesystem::exists(path)) fail("{}: no such mask file", path.string());
  GDALDataset* probe = static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  if (probe != nullptr) {
    GDALClose(probe);
    mask.impl_->kind = Impl::Kind::raster;
    mask.impl_->raster = RasterSource::open(path, GridCheck::any);
    const Georef& m = mask.impl_->raster->georef();
    const double tol = 1e-6 * dsm.transform.cell_width_m;
    if (m.width != dsm.width || m.height != dsm.height ||
        std::fabs(m.transform.origin_x - dsm.transform.origin_x) > tol ||
        std::fabs(m.transform.origin_y - dsm.transform.origin_y) > tol ||
        std::fabs(m.transform.cell_width_m - dsm.transform.cell_width_m) > tol ||
        std::fabs(m.transform.cell_height_m - dsm.transform.cell_height_m) > tol)
      fail(
          "{}: mask grid ({}x{}) does not match the DSM grid ({}x{}, origin {}, {}, cell {} m); "
          "align it: gdalwarp -te {} {} {} {} -ts {} {} -r near {} aligned_mask.tif",
          path.string(), m.width, m.height, dsm.width, dsm.height, dsm.transform.origin_x,
          dsm.transform.origin_y, dsm.transform.cell_width_m, dsm.transform.origin_x,
          dsm.transform.origin_y - dsm.height * dsm.transform.cell_height_m,
          dsm.transform.origin_x + dsm.width * dsm.transform.cell_width_m, dsm.transform.origin_y,
          dsm.width, dsm.height, path.string());
    return mask;
  }
  mask.impl_->vector = static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr));
  if (mask.impl_->vector == nullptr || mask.impl_->vector->GetLayerCount() == 0)
    fail("{}: neither a raster nor a vector layer GDAL/OGR can read", path.string());
  mask.impl_->kind = Impl::Kind::vector;
  return mask;
}

std::vector<std::uint8_t> TargetMask::read(std::int64_t row, std::int64_t col, std::int64_t width,
                                           std::int64_t height) const {
  const auto count = static_cast<std::size_t>(width * height);
  switch (impl_->kind) {
    case Impl::Kind::all:
      return std::vector<std::uint8_t>(count, 1);
    case Impl::Kind::raster: {
      const Raster<float> window = impl_->raster->read_window(row, col, width, height);
      std::vector<std::uint8_t> out(count);
      for (std::size_t i = 0; i < count; ++i)
        out[i] = (!std::isnan(window.data[i]) && window.data[i] != 0.0f) ? 1 : 0;
      return out;
    }
    case Impl::Kind::vector:
      break;
  }
  std::vector<std::uint8_t> out(count, 0);
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDataset* target =
      mem->Create("", static_cast<int>(width), static_cast<int>(height), 1, GDT_Byte, nullptr);
  double gt[6];
  impl_->dsm.transform.window(row, col).to_gdal(gt);
  target->SetGeoTransform(gt);
  if (!impl_->dsm.crs_wkt.empty()) target->SetProjection(impl_->dsm.crs_wkt.c_str());
  std::vector<OGRLayerH> layers;
  for (int i = 0; i < impl_->vector->GetLayerCount(); ++i)
    layers.push_back(OGRLayer::ToHandle(impl_->vector->GetLayer(i)));
  int band = 1;
  double burn = 1.0;
  CPLErrorReset();
  CPLErr status =
      GDALRasterizeLayers(GDALDataset::ToHandle(target), 1, &band, static_cast<int>(layers.size()),
                          layers.data(), nullptr, nullptr, &burn, nullptr, nullptr, nullptr);
  if (status == CE_None)
    status = target->GetRasterBand(1)->RasterIO(
        GF_Read, 0, 0, static_cast<int>(width), static_cast<int>(height), out.data(),
        static_cast<int>(width), static_cast<int>(height), GDT_Byte, 0, 0, nullptr);
  GDALClose(target);
  if (status != CE_None)
    fail("{}: rasterising the layer failed ({})", impl_->path.string(), CPLGetLastErrorMsg());
  return out;
}

std::string TargetMask::describe() const {
  switch (impl_->kind) {
    case Impl::Kind::all:
      return "every DSM cell";
    case Impl::Kind::raster:
      return "non-zero cells of " + impl_->path.string();
    case Impl::Kind::vector:
      return "cells of the features in " + impl_->path.string();
  }
  return "";
}

}  // namespace umbra::raster

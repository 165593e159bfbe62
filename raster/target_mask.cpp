#include "raster/target_mask.hpp"

#include <gdal_alg.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cmath>
#include <memory>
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

namespace {

// Refuses, before any work, a layer whose features all lie outside the DSM (in the DSM's CRS):
// a layer in another place or with a wrong CRS would give an all-nodata output.
void require_overlap(GDALDataset& vector, const std::filesystem::path& path, const Georef& dsm) {
  OGRSpatialReference dsm_srs;
  const bool have_dsm_srs =
      !dsm.crs_wkt.empty() && dsm_srs.importFromWkt(dsm.crs_wkt.c_str()) == OGRERR_NONE;
  dsm_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  const double x0 = dsm.transform.origin_x, y1 = dsm.transform.origin_y;
  const double x1 = x0 + dsm.width * dsm.transform.cell_width_m;
  const double y0 = y1 - dsm.height * dsm.transform.cell_height_m;
  std::string extents;
  for (int i = 0; i < vector.GetLayerCount(); ++i) {
    OGRLayer* layer = vector.GetLayer(i);
    OGREnvelope e;
    if (layer->GetExtent(&e, TRUE) != OGRERR_NONE) continue;  // an empty layer
    const OGRSpatialReference* srs = layer->GetSpatialRef();
    if (srs != nullptr && have_dsm_srs && !srs->IsSame(&dsm_srs)) {
      OGRSpatialReference from(*srs);
      from.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      std::unique_ptr<OGRCoordinateTransformation> to_dsm(
          OGRCreateCoordinateTransformation(&from, &dsm_srs));
      if (!to_dsm) return;  // GDALRasterizeLayers reports it
      double xs[4] = {e.MinX, e.MaxX, e.MinX, e.MaxX}, ys[4] = {e.MinY, e.MinY, e.MaxY, e.MaxY};
      if (!to_dsm->Transform(4, xs, ys)) return;
      e.MinX = *std::min_element(xs, xs + 4), e.MaxX = *std::max_element(xs, xs + 4);
      e.MinY = *std::min_element(ys, ys + 4), e.MaxY = *std::max_element(ys, ys + 4);
    }
    if (e.MaxX >= x0 && e.MinX <= x1 && e.MaxY >= y0 && e.MinY <= y1) return;
    extents += fmt::format("{}{:.1f} {:.1f} {:.1f} {:.1f}", extents.empty() ? "" : "; ", e.MinX,
                           e.MinY, e.MaxX, e.MaxY);
  }
  fail(
      "--mask {}: 0 target cells: its features (extent {}) lie outside the DSM (extent {:.1f} "
      "{:.1f} {:.1f} {:.1f}); is the layer's CRS right?",
      path.string(), extents.empty() ? "empty" : extents, x0, y0, x1, y1);
}

}  // namespace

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
  require_overlap(*mask.impl_->vector, path, dsm);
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

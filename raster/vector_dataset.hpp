#pragma once
// raster/'s own handle on OGR vector files (GDAL types stay inside raster/): an owning dataset
// pointer and the one way a footprint file is opened, with the one refusal.
#include <gdal_priv.h>

#include <filesystem>
#include <memory>

namespace umbra::raster {

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

// The file's vector layers, or umbra::Error "PATH: not a vector layer GDAL/OGR can read".
DatasetPtr open_vector(const std::filesystem::path& path);

}  // namespace umbra::raster

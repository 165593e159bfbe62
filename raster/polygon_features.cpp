#include "raster/polygon_features.hpp"

#include <cmath>

#include "core/error.hpp"
#include "core/output_file.hpp"
#include "raster/gdal_io.hpp"
#include "raster/vector_dataset.hpp"

namespace umbra::raster {
namespace {

const char* vector_driver_for(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".geojson" || ext == ".json") return "GeoJSON";
  if (ext == ".gpkg") return "GPKG";
  fail("{}: unknown vector format (use .geojson or .gpkg)", path.string());
}

}  // namespace

void write_polygon_layer(const std::filesystem::path& path, const PolygonLayer& layer) {
  ensure_gdal_registered();
  const char* driver_name = vector_driver_for(path);
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName(driver_name);
  if (driver == nullptr) fail("{}: this GDAL has no {} driver", path.string(), driver_name);
  OutputFile file(path);
  {
    DatasetPtr out(driver->Create(file.temp_path().c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    if (!out) fail("{}: cannot create the {} file", path.string(), driver_name);
    OGRSpatialReference srs;
    srs.SetFromUserInput(layer.crs_wkt.c_str());
    OGRLayer* ogr = out->CreateLayer(layer.name.c_str(), &srs, wkbPolygon, nullptr);
    if (ogr == nullptr) fail("{}: cannot create its layer", path.string());
    for (const auto& name : layer.text_fields) {
      OGRFieldDefn f(name.c_str(), OFTString);
      ogr->CreateField(&f);
    }
    for (const auto& name : layer.integer_fields) {
      OGRFieldDefn f(name.c_str(), OFTInteger64);
      ogr->CreateField(&f);
    }
    for (const auto& name : layer.real_fields) {
      OGRFieldDefn f(name.c_str(), OFTReal);
      ogr->CreateField(&f);
    }
    for (std::size_t i = 0; i < layer.features.size(); ++i) {
      const PolygonFeature& pf = layer.features[i];
      OGRFeature feature(ogr->GetLayerDefn());
      for (std::size_t k = 0; k < layer.text_fields.size(); ++k)
        feature.SetField(layer.text_fields[k].c_str(), pf.texts.at(k).c_str());
      for (std::size_t k = 0; k < layer.integer_fields.size(); ++k)
        feature.SetField(layer.integer_fields[k].c_str(), static_cast<GIntBig>(pf.integers.at(k)));
      for (std::size_t k = 0; k < layer.real_fields.size(); ++k)
        if (std::isfinite(pf.reals.at(k)))
          feature.SetField(layer.real_fields[k].c_str(), pf.reals[k]);
      OGRPolygon polygon = ogr_polygon(pf.rings);
      feature.SetGeometry(&polygon);
      if (ogr->CreateFeature(&feature) != OGRERR_NONE)
        fail("{}: cannot write feature {}", path.string(), i);
    }
  }
  file.commit();
}

}  // namespace umbra::raster

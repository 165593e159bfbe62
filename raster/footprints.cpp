#include "raster/footprints.hpp"

#include <cpl_string.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "core/error.hpp"
#include "core/output_file.hpp"
#include "raster/gdal_io.hpp"
#include "raster/vector_dataset.hpp"

namespace umbra::raster {
namespace {

int field_index(OGRLayer& layer, const std::string& name, const std::filesystem::path& path) {
  const int i = layer.GetLayerDefn()->GetFieldIndex(name.c_str());
  if (i < 0) {
    std::string fields;
    for (int f = 0; f < layer.GetLayerDefn()->GetFieldCount(); ++f)
      fields += (f ? ", " : "") + std::string(layer.GetLayerDefn()->GetFieldDefn(f)->GetNameRef());
    fail("{}: no field \"{}\" (the layer has: {})", path.string(), name,
         fields.empty() ? "no fields" : fields);
  }
  return i;
}

double number_field(OGRFeature& f, int index, const std::string& name,
                    const std::filesystem::path& path) {
  if (!f.IsFieldSetAndNotNull(index))
    fail("{}: feature {} has no {} value", path.string(), f.GetFID(), name);
  const char* text = f.GetFieldAsString(index);
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0' || !std::isfinite(v))
    fail("{}: feature {}: {} '{}' is not a number", path.string(), f.GetFID(), name, text);
  return v;
}

}  // namespace

void append_plan_rings(const OGRGeometry& g, std::vector<Ring>& rings) {
  const auto add = [&](const OGRLinearRing* r) {
    if (r == nullptr || r->getNumPoints() < 4) return;
    Ring ring;
    for (int i = 0; i < r->getNumPoints(); ++i) ring.push_back({r->getX(i), r->getY(i)});
    rings.push_back(std::move(ring));
  };
  switch (wkbFlatten(g.getGeometryType())) {
    case wkbPolygon:
      add(g.toPolygon()->getExteriorRing());
      for (int i = 0; i < g.toPolygon()->getNumInteriorRings(); ++i)
        add(g.toPolygon()->getInteriorRing(i));
      break;
    case wkbMultiPolygon:
    case wkbGeometryCollection:
      for (const OGRGeometry* part : *g.toGeometryCollection()) append_plan_rings(*part, rings);
      break;
    default:
      break;
  }
}

DatasetPtr open_vector(const std::filesystem::path& path) {
  ensure_gdal_registered();
  DatasetPtr ds(static_cast<GDALDataset*>(
      GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
  if (!ds || ds->GetLayerCount() == 0)
    fail("{}: not a vector layer GDAL/OGR can read", path.string());
  return ds;
}

FootprintSet read_footprints(const std::filesystem::path& path, const FootprintFields& fields) {
  DatasetPtr ds = open_vector(path);
  OGRLayer& layer = *ds->GetLayer(0);
  FootprintSet set;
  if (const OGRSpatialReference* srs = layer.GetSpatialRef()) {
    if (srs->IsGeographic())
      fail("{}: geographic CRS (degrees); reproject the footprints to a projected CRS in metres",
           path.string());
    char* wkt = nullptr;
    srs->exportToWkt(&wkt);
    set.crs_wkt = wkt;
    CPLFree(wkt);
  }
  const int height_index = fields.height.empty() ? -1 : field_index(layer, fields.height, path);
  const int base_index = fields.base.empty() ? -1 : field_index(layer, fields.base, path);
  layer.ResetReading();
  for (auto& feature : layer) {
    Footprint fp;
    fp.id = std::to_string(feature->GetFID());
    fp.height_m =
        height_index >= 0 ? number_field(*feature, height_index, fields.height, path) : 0.0;
    if (fp.height_m < 0 || fp.height_m > 1000)
      fail("{}: feature {}: height {} m is not a building height", path.string(), fp.id,
           fp.height_m);
    const double base =
        base_index >= 0 ? number_field(*feature, base_index, fields.base, path) : fields.ground_m;
    fp.roof_m = base + fp.height_m;
    const OGRGeometry* geometry = feature->GetGeometryRef();
    if (geometry == nullptr) fail("{}: feature {} has no geometry", path.string(), fp.id);
    switch (wkbFlatten(geometry->getGeometryType())) {
      case wkbPolygon:
      case wkbMultiPolygon:
        append_plan_rings(*geometry, fp.rings);
        break;
      default:
        fail("{}: feature {} is a {}, not a polygon", path.string(), fp.id,
             geometry->getGeometryName());
    }
    if (fp.rings.empty()) fail("{}: feature {} has an empty polygon", path.string(), fp.id);
    set.footprints.push_back(std::move(fp));
  }
  if (set.footprints.empty()) fail("{}: no footprints in the first layer", path.string());
  return set;
}

void write_footprint_dsm(const std::filesystem::path& footprints, const FootprintFields& fields,
                         const FootprintDsmGrid& grid, const std::filesystem::path& output) {
  const FootprintSet set = read_footprints(footprints, fields);
  Raster<float> dsm;
  if (grid.ground) {
    const RasterSource ground = RasterSource::open(*grid.ground, GridCheck::metric_north_up);
    dsm = ground.read_all();
    dsm.nodata = NAN;
  } else {
    if (!(grid.cell_m > 0) || !(grid.margin_m >= 0))
      fail("footprint DSM: the cell size must be > 0 and the margin >= 0");
    double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
    for (const Footprint& f : set.footprints)
      for (const Ring& r : f.rings)
        for (const auto& p : r) {
          x0 = std::min(x0, p[0]), x1 = std::max(x1, p[0]);
          y0 = std::min(y0, p[1]), y1 = std::max(y1, p[1]);
        }
    Georef g;
    g.transform = {std::floor((x0 - grid.margin_m) / grid.cell_m) * grid.cell_m, grid.cell_m,
                   std::ceil((y1 + grid.margin_m) / grid.cell_m) * grid.cell_m, grid.cell_m};
    g.width = static_cast<std::int64_t>(
        std::ceil((x1 + grid.margin_m - g.transform.origin_x) / grid.cell_m));
    g.height = static_cast<std::int64_t>(
        std::ceil((g.transform.origin_y - (y0 - grid.margin_m)) / grid.cell_m));
    if (g.width * g.height > 400'000'000)
      fail("{}: a {} x {} footprint DSM is too large; use a larger --cell", footprints.string(),
           g.width, g.height);
    g.crs_wkt = set.crs_wkt;
    dsm = Raster<float>(g, std::nullopt, static_cast<float>(fields.ground_m));
  }
  // Heights burnt from the attribute onto a zero grid, then added to the ground.
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  DatasetPtr heights(mem->Create("", static_cast<int>(dsm.width()), static_cast<int>(dsm.height()),
                                 1, GDT_Float32, nullptr));
  double gt[6];
  dsm.georef.transform.to_gdal(gt);
  heights->SetGeoTransform(gt);
  if (!dsm.georef.crs_wkt.empty()) heights->SetProjection(dsm.georef.crs_wkt.c_str());
  DatasetPtr vector = open_vector(footprints);
  OGRLayerH layer = OGRLayer::ToHandle(vector->GetLayer(0));
  int band = 1;
  const std::string attribute = "ATTRIBUTE=" + fields.height;
  const char* options[] = {attribute.c_str(), nullptr};
  CPLErrorReset();
  std::vector<float> burnt(dsm.data.size(), 0.0f);
  CPLErr status =
      GDALRasterizeLayers(GDALDataset::ToHandle(heights.get()), 1, &band, 1, &layer, nullptr,
                          nullptr, nullptr, const_cast<char**>(options), nullptr, nullptr);
  if (status == CE_None)
    status = heights->GetRasterBand(1)->RasterIO(
        GF_Read, 0, 0, static_cast<int>(dsm.width()), static_cast<int>(dsm.height()), burnt.data(),
        static_cast<int>(dsm.width()), static_cast<int>(dsm.height()), GDT_Float32, 0, 0, nullptr);
  if (status != CE_None)
    fail("{}: rasterising the footprints failed ({})", footprints.string(), CPLGetLastErrorMsg());
  for (std::size_t i = 0; i < dsm.data.size(); ++i) dsm.data[i] += burnt[i];
  write_geotiff(output, dsm);
}

}  // namespace umbra::raster

namespace umbra::raster {
namespace {

// GeoJSON is UTF-8; a DBF with neither a .cpg nor a code page byte hands its names and strings
// over as stored, which for Swedish and Dutch data is Latin-1 ("OPERAT\xd6R"). Text that is not
// UTF-8 already is read as Latin-1 (what such DBFs hold in practice) and converted.
std::string as_utf8(const char* text) {
  if (CPLIsUTF8(text, -1)) return text;
  char* recoded = CPLRecode(text, CPL_ENC_ISO8859_1, CPL_ENC_UTF8);
  std::string out(recoded);
  CPLFree(recoded);
  return out;
}

}  // namespace

void annotate_footprints(const std::filesystem::path& input, const std::filesystem::path& output,
                         const std::vector<std::string>& names,
                         const std::vector<std::vector<double>>& values) {
  DatasetPtr in = open_vector(input);
  OGRLayer& source = *in->GetLayer(0);
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GeoJSON");
  if (driver == nullptr) fail("{}: this GDAL has no GeoJSON driver", output.string());
  OutputFile file(output);
  {
    DatasetPtr out(driver->Create(file.temp_path().c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    if (!out) fail("{}: cannot create the GeoJSON file", output.string());
    OGRLayer* layer =
        out->CreateLayer(source.GetName(), source.GetSpatialRef(), source.GetGeomType(), nullptr);
    if (layer == nullptr) fail("{}: cannot create its layer", output.string());
    OGRFeatureDefn* defn = source.GetLayerDefn();
    std::vector<int> same_index;  // the copies' fields are the source's, in order
    for (int f = 0; f < defn->GetFieldCount(); ++f) {
      OGRFieldDefn field(defn->GetFieldDefn(f));
      field.SetName(as_utf8(field.GetNameRef()).c_str());
      if (layer->CreateField(&field) != OGRERR_NONE)
        fail("{}: cannot copy the field {}", output.string(), field.GetNameRef());
      same_index.push_back(f);
    }
    std::vector<int> index;
    for (const std::string& name : names) {
      if (defn->GetFieldIndex(name.c_str()) >= 0)
        fail("{}: already has a field \"{}\", which this output would replace", input.string(),
             name);
      OGRFieldDefn field(name.c_str(), OFTReal);
      if (layer->CreateField(&field) != OGRERR_NONE)
        fail("{}: cannot add the field {}", output.string(), name);
      index.push_back(layer->GetLayerDefn()->GetFieldIndex(name.c_str()));
    }
    source.ResetReading();
    std::size_t i = 0;
    for (auto& feature : source) {
      if (i >= values.size()) fail("{}: has more features than were read", input.string());
      OGRFeature copy(layer->GetLayerDefn());
      copy.SetFrom(feature.get(), same_index.data());
      for (const int f : same_index)
        if (defn->GetFieldDefn(f)->GetType() == OFTString && feature->IsFieldSetAndNotNull(f))
          copy.SetField(f, as_utf8(feature->GetFieldAsString(f)).c_str());
      for (std::size_t k = 0; k < names.size(); ++k) {
        const double v = values[i][k];
        if (std::isfinite(v))
          copy.SetField(index[k], v);
        else
          copy.SetFieldNull(index[k]);
      }
      if (layer->CreateFeature(&copy) != OGRERR_NONE)
        fail("{}: cannot write feature {}", output.string(), feature->GetFID());
      ++i;
    }
  }
  file.commit();
}

}  // namespace umbra::raster

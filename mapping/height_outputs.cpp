#include "mapping/height_outputs.hpp"

#include <fmt/format.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "core/error.hpp"
#include "core/output_file.hpp"
#include "raster/footprint_geometry.hpp"
#include "raster/footprints.hpp"
#include "raster/gdal_io.hpp"

namespace umbra::mapping {
namespace {

std::string number(double v) { return std::isfinite(v) ? fmt::format("{:.2f}", v) : ""; }

std::string csv_text(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (const char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

double signed_area(const raster::Ring& r) {
  double a = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const auto& p = r[i];
    const auto& q = r[(i + 1) % r.size()];
    a += p[0] * q[1] - q[0] * p[1];
  }
  return 0.5 * a;
}

// The rings as polygons: each outer ring (counter-clockwise) with the holes inside it
// (clockwise); a ring inside an odd number of others is a hole of the smallest of them.
std::vector<std::vector<raster::Ring>> polygons_of(std::vector<raster::Ring> rings) {
  for (auto& r : rings)
    if (r.size() > 1 && r.front() == r.back()) r.pop_back();
  std::vector<int> parent(rings.size(), -1);
  std::vector<bool> hole(rings.size(), false);
  for (std::size_t i = 0; i < rings.size(); ++i) {
    int depth = 0;
    double smallest = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < rings.size(); ++j) {
      if (i == j || rings[j].size() < 3 || rings[i].empty()) continue;
      const raster::PlanPolygon pj = raster::make_plan_polygon({rings[j]});
      if (!raster::contains(pj, rings[i][0][0], rings[i][0][1])) continue;
      ++depth;
      const double a = std::abs(signed_area(rings[j]));
      if (a < smallest) smallest = a, parent[i] = static_cast<int>(j);
    }
    hole[i] = depth % 2 == 1;
  }
  std::vector<std::vector<raster::Ring>> out;
  std::vector<int> slot(rings.size(), -1);
  for (std::size_t i = 0; i < rings.size(); ++i)
    if (!hole[i] && rings[i].size() >= 3) {
      if (signed_area(rings[i]) < 0) std::reverse(rings[i].begin(), rings[i].end());
      slot[i] = static_cast<int>(out.size());
      out.push_back({rings[i]});
    }
  for (std::size_t i = 0; i < rings.size(); ++i)
    if (hole[i] && parent[i] >= 0 && slot[static_cast<std::size_t>(parent[i])] >= 0) {
      if (signed_area(rings[i]) > 0) std::reverse(rings[i].begin(), rings[i].end());
      out[static_cast<std::size_t>(slot[static_cast<std::size_t>(parent[i])])].push_back(rings[i]);
    }
  return out;
}

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};

}  // namespace

double HeightReport::above_ground(std::size_t f, double roof) const {
  return std::isfinite(ground_m[f]) ? roof - ground_m[f] : roof;
}

const HeightReading* HeightReport::first_reading(std::size_t f) const {
  const auto& methods = estimates[f].methods;
  return methods.empty() || methods[0].readings.empty() ? nullptr : &methods[0].readings[0];
}

void write_heights_csv(std::ostream& out, const HeightReport& r) {
  out << "id,method,height_m,low_m,high_m,signals,i8,iinf,roof_m,ground_m,reference_m\n";
  for (std::size_t f = 0; f < r.estimates.size(); ++f) {
    for (const MethodEstimate& e : r.estimates[f].methods)
      for (const HeightReading& h : e.readings)
        out << csv_text(r.buildings.buildings[f].id) << ',' << h.name << ','
            << number(r.above_ground(f, h.roof_m)) << ',' << number(r.above_ground(f, h.low_m))
            << ',' << number(r.above_ground(f, h.high_m)) << ',' << e.signals << ',' << h.i8 << ','
            << r.estimates[f].iinf << ',' << number(h.roof_m) << ',' << number(r.ground_m[f]) << ','
            << number(r.buildings.buildings[f].reference_height_m) << '\n';
  }
}

void write_peaks_csv(std::ostream& out, const HeightReport& r) {
  out << "id,method,rank,height_m,strength_db_per_m,width_m\n";
  for (std::size_t f = 0; f < r.estimates.size(); ++f) {
    for (const MethodEstimate& e : r.estimates[f].methods)
      for (std::size_t k = 0; k < e.curve.peaks.size(); ++k) {
        const Peak& p = e.curve.peaks[k];
        out << csv_text(r.buildings.buildings[f].id) << ',' << method_name(e.method) << ',' << k + 1
            << ',' << number(r.above_ground(f, p.height_m)) << ','
            << fmt::format("{:.4f}", p.strength) << ',' << number(p.width_m) << '\n';
      }
  }
}

void write_heights_geojson(const std::filesystem::path& path, const std::filesystem::path& source,
                           const HeightReport& r) {
  std::vector<std::vector<double>> values;
  for (std::size_t f = 0; f < r.estimates.size(); ++f)
    values.push_back({r.first_reading(f) ? r.above_ground(f, r.first_reading(f)->roof_m) : NAN});
  if (r.buildings.from_ogr) {
    raster::annotate_footprints(source, path, {"height_m"}, values);
    return;
  }
  raster::ensure_gdal_registered();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GeoJSON");
  if (driver == nullptr) fail("{}: this GDAL has no GeoJSON driver", path.string());
  OutputFile file(path);
  {
    std::unique_ptr<GDALDataset, DatasetCloser> out(
        driver->Create(file.temp_path().c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    if (!out) fail("{}: cannot create the GeoJSON file", path.string());
    OGRSpatialReference srs;
    srs.importFromWkt(r.buildings.crs_wkt.c_str());
    OGRLayer* layer = out->CreateLayer("buildings", &srs, wkbMultiPolygon, nullptr);
    if (layer == nullptr) fail("{}: cannot create its layer", path.string());
    std::vector<std::string> names{"id"};
    for (const Building& b : r.buildings.buildings)
      for (const auto& [name, value] : b.attributes)
        if (name != "height_m" && std::find(names.begin(), names.end(), name) == names.end())
          names.push_back(name);
    for (const std::string& name : names) {
      OGRFieldDefn field(name.c_str(), OFTString);
      layer->CreateField(&field);
    }
    OGRFieldDefn height("height_m", OFTReal);
    layer->CreateField(&height);
    for (std::size_t f = 0; f < r.buildings.buildings.size(); ++f) {
      const Building& b = r.buildings.buildings[f];
      OGRFeature feature(layer->GetLayerDefn());
      feature.SetField("id", b.id.c_str());
      for (const auto& [name, value] : b.attributes)
        if (name != "height_m") feature.SetField(name.c_str(), value.c_str());
      if (std::isfinite(values[f][0])) feature.SetField("height_m", values[f][0]);
      OGRMultiPolygon geometry;
      for (const auto& polygon : polygons_of(b.rings)) {
        OGRPolygon p;
        for (const raster::Ring& ring : polygon) {
          OGRLinearRing lr;
          for (const auto& v : ring) lr.addPoint(v[0], v[1]);
          lr.closeRings();
          p.addRing(&lr);
        }
        geometry.addGeometry(&p);
      }
      feature.SetGeometry(&geometry);
      if (layer->CreateFeature(&feature) != OGRERR_NONE)
        fail("{}: cannot write building {}", path.string(), b.id);
    }
  }
  file.commit();
}

void write_lod1_cityjson(const std::filesystem::path& path, const HeightReport& r) {
  constexpr double kScale = 0.001;
  double tx = std::numeric_limits<double>::infinity(), ty = tx, tz = 0;
  for (const Building& b : r.buildings.buildings)
    for (const auto& ring : b.rings)
      for (const auto& p : ring) tx = std::min(tx, p[0]), ty = std::min(ty, p[1]);
  if (!std::isfinite(tx)) tx = ty = 0;
  nlohmann::ordered_json doc;
  doc["type"] = "CityJSON";
  doc["version"] = "2.0";
  doc["transform"] = {{"scale", {kScale, kScale, kScale}},
                      {"translate", {std::floor(tx), std::floor(ty), tz}}};
  OGRSpatialReference srs;
  if (srs.importFromWkt(r.buildings.crs_wkt.c_str()) == OGRERR_NONE) {
    const char* code = srs.GetAuthorityCode(nullptr);
    const char* auth = srs.GetAuthorityName(nullptr);
    if (code != nullptr && auth != nullptr && std::string(auth) == "EPSG")
      doc["metadata"]["referenceSystem"] =
          fmt::format("https://www.opengis.net/def/crs/EPSG/0/{}", code);
  }
  nlohmann::ordered_json objects = nlohmann::ordered_json::object();
  nlohmann::json vertices = nlohmann::json::array();
  const auto vertex = [&](double x, double y, double z) {
    vertices.push_back({std::llround((x - std::floor(tx)) / kScale),
                        std::llround((y - std::floor(ty)) / kScale), std::llround(z / kScale)});
    return vertices.size() - 1;
  };
  for (std::size_t f = 0; f < r.buildings.buildings.size(); ++f) {
    const HeightReading* reading = r.first_reading(f);
    if (reading == nullptr) continue;
    const Building& b = r.buildings.buildings[f];
    const double roof = reading->roof_m;
    const double base = std::isfinite(r.ground_m[f]) ? r.ground_m[f] : 0.0;
    if (!std::isfinite(roof) || roof <= base + 0.1) continue;
    nlohmann::json shell = nlohmann::json::array(), values = nlohmann::json::array();
    for (const auto& polygon : polygons_of(b.rings)) {
      nlohmann::json bottom = nlohmann::json::array(), top = nlohmann::json::array();
      std::vector<std::vector<std::size_t>> low(polygon.size()), high(polygon.size());
      for (std::size_t k = 0; k < polygon.size(); ++k)
        for (const auto& p : polygon[k]) {
          low[k].push_back(vertex(p[0], p[1], base));
          high[k].push_back(vertex(p[0], p[1], roof));
        }
      for (std::size_t k = 0; k < polygon.size(); ++k) {
        std::vector<std::size_t> down(low[k].rbegin(), low[k].rend());  // faces downwards
        bottom.push_back(down);
        top.push_back(high[k]);
        for (std::size_t i = 0; i < low[k].size(); ++i) {
          const std::size_t j = (i + 1) % low[k].size();
          shell.push_back({{low[k][i], low[k][j], high[k][j], high[k][i]}});
          values.push_back(2);
        }
      }
      shell.push_back(bottom);
      values.push_back(0);
      shell.push_back(top);
      values.push_back(1);
    }
    nlohmann::ordered_json object;
    object["type"] = "Building";
    object["attributes"] = {{"measuredHeight", std::round((roof - base) * 100) / 100},
                            {"umbra_method", reading->name}};
    object["geometry"] = {
        {{"type", "Solid"},
         {"lod", "1"},
         {"boundaries", {shell}},
         {"semantics",
          {{"surfaces",
            {{{"type", "GroundSurface"}}, {{"type", "RoofSurface"}}, {{"type", "WallSurface"}}}},
           {"values", {values}}}}}};
    objects[b.id] = object;
  }
  doc["CityObjects"] = objects;
  doc["vertices"] = vertices;
  write_text_file(path, [&](std::ostream& out) { out << doc.dump() << "\n"; });
}

}  // namespace umbra::mapping

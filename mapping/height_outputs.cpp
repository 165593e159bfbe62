#include "mapping/height_outputs.hpp"

#include <fmt/format.h>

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
  std::vector<double> heights;
  for (const auto& v : values) heights.push_back(v[0]);
  raster::write_buildings_geojson(path, r.buildings, "height_m", heights);
}

void write_lod1_cityjson(const std::filesystem::path& path, const HeightReport& r) {
  constexpr double kScale = 0.001;
  double tx = std::numeric_limits<double>::infinity(), ty = tx, tz = 0;
  for (const raster::Building& b : r.buildings.buildings)
    for (const auto& ring : b.rings)
      for (const auto& p : ring) tx = std::min(tx, p[0]), ty = std::min(ty, p[1]);
  if (!std::isfinite(tx)) tx = ty = 0;
  nlohmann::ordered_json doc;
  doc["type"] = "CityJSON";
  doc["version"] = "2.0";
  doc["transform"] = {{"scale", {kScale, kScale, kScale}},
                      {"translate", {std::floor(tx), std::floor(ty), tz}}};
  if (const auto code = raster::crs_epsg_code(r.buildings.crs_wkt))
    doc["metadata"]["referenceSystem"] =
        fmt::format("https://www.opengis.net/def/crs/EPSG/0/{}", *code);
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
    const raster::Building& b = r.buildings.buildings[f];
    const double roof = reading->roof_m;
    const double base = std::isfinite(r.ground_m[f]) ? r.ground_m[f] : 0.0;
    if (!std::isfinite(roof) || roof <= base + 0.1) continue;
    nlohmann::json shell = nlohmann::json::array(), values = nlohmann::json::array();
    for (const auto& polygon : raster::polygons_of(b.rings)) {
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

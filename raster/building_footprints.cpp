#include "raster/building_footprints.hpp"

#include <cpl_minixml.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/output_file.hpp"
#include "raster/footprint_cells.hpp"
#include "raster/footprint_geometry.hpp"
#include "raster/gdal_io.hpp"
#include "raster/vector_dataset.hpp"

namespace umbra::raster {
namespace {

using Point3 = std::array<double, 3>;
using Ring3 = std::vector<Point3>;
using Face = std::vector<Ring3>;  // outer ring, then holes

struct Faces {
  std::vector<Face> faces;
  std::vector<bool> ground;  // per face: a declared ground surface
};

// Newell's normal of a ring (twice the area vector).
Point3 newell_normal(const Ring3& r) {
  Point3 n{0, 0, 0};
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Point3& a = r[i];
    const Point3& b = r[(i + 1) % r.size()];
    n[0] += (a[1] - b[1]) * (a[2] + b[2]);
    n[1] += (a[2] - b[2]) * (a[0] + b[0]);
    n[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  return n;
}

void add_polygons(const OGRGeometry& g, OGRMultiPolygon& parts) {
  const auto type = wkbFlatten(g.getGeometryType());
  if (type == wkbPolygon) {
    parts.addGeometry(&g);
  } else if (type == wkbMultiPolygon || type == wkbGeometryCollection) {
    for (const OGRGeometry* part : *g.toGeometryCollection()) add_polygons(*part, parts);
  }
}

// The plan outline of a 3D building and the height of its ground surface.
void outline_of(const Faces& f, const std::string& where, Building& b) {
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < f.faces.size(); ++i)
    if (f.ground[i]) chosen.push_back(i);
  double zmin = std::numeric_limits<double>::infinity();
  for (const Face& face : f.faces)
    for (const Point3& p : face.front()) zmin = std::min(zmin, p[2]);
  if (chosen.empty()) {  // the lowest horizontal faces
    for (std::size_t i = 0; i < f.faces.size(); ++i) {
      const Ring3& outer = f.faces[i].front();
      const Point3 n = newell_normal(outer);
      const double norm = std::hypot(n[0], n[1], n[2]);
      double zmax = -std::numeric_limits<double>::infinity();
      for (const Point3& p : outer) zmax = std::max(zmax, p[2]);
      if (norm > 0.02 && std::abs(n[2]) >= 0.98 * norm && zmax <= zmin + 0.5) chosen.push_back(i);
    }
  }
  const bool whole_outline = chosen.empty();
  if (whole_outline)  // no floor: everything seen from above
    for (std::size_t i = 0; i < f.faces.size(); ++i) chosen.push_back(i);
  if (!OGRGeometryFactory::haveGEOS())
    fail("{}: merging the faces of a 3D building needs GDAL built with GEOS", where);
  OGRMultiPolygon parts;
  double ground = std::numeric_limits<double>::infinity();
  for (const std::size_t i : chosen) {
    const Point3 n = newell_normal(f.faces[i].front());
    if (std::abs(n[2]) < 0.02) continue;  // a wall: no area in plan
    for (const Point3& q : f.faces[i].front()) ground = std::min(ground, q[2]);
    OGRPolygon p = ogr_polygon(f.faces[i]);
    if (p.IsValid()) {
      parts.addGeometry(&p);
    } else if (std::unique_ptr<OGRGeometry> fixed{p.MakeValid()}) {
      add_polygons(*fixed, parts);  // a self-touching face: its valid parts
    }
  }
  if (parts.getNumGeometries() == 0) fail("{}: no face with an area in plan", where);
  std::unique_ptr<OGRGeometry> merged(parts.UnionCascaded());
  if (!merged) fail("{}: could not merge its faces into one outline", where);
  append_plan_rings(*merged, b.rings);
  if (b.rings.empty()) fail("{}: its faces merge into no polygon", where);
  b.ground_m = whole_outline ? zmin : ground;
}

// ---- OGR sources -------------------------------------------------------------------------

void collect_faces(const OGRGeometry& g, Faces& out) {
  switch (wkbFlatten(g.getGeometryType())) {
    case wkbPolygon:
    case wkbTriangle: {
      const OGRPolygon& p = *g.toPolygon();
      Face face;
      const auto add_ring = [&](const OGRLinearRing* r) {
        Ring3 ring;
        for (int i = 0; i + 1 < r->getNumPoints(); ++i)
          ring.push_back({r->getX(i), r->getY(i), r->getZ(i)});
        if (ring.size() >= 3) face.push_back(std::move(ring));
      };
      if (p.getExteriorRing() == nullptr) return;
      add_ring(p.getExteriorRing());
      if (face.empty()) return;
      for (int i = 0; i < p.getNumInteriorRings(); ++i) add_ring(p.getInteriorRing(i));
      out.faces.push_back(std::move(face));
      out.ground.push_back(false);
      break;
    }
    case wkbMultiPolygon:
    case wkbGeometryCollection:
      for (const OGRGeometry* part : *g.toGeometryCollection()) collect_faces(*part, out);
      break;
    case wkbPolyhedralSurface:
    case wkbTIN:
      for (const OGRPolygon* part : *g.toPolyhedralSurface()) collect_faces(*part, out);
      break;
    default:
      break;
  }
}

std::string pick_id_field(OGRFeatureDefn& defn, const std::string& requested,
                          const std::filesystem::path& path) {
  if (!requested.empty()) {
    if (requested == "fid" && defn.GetFieldIndex("fid") < 0) return "";
    if (defn.GetFieldIndex(requested.c_str()) < 0)
      fail("{}: no field \"{}\" for --id-field", path.string(), requested);
    return requested;
  }
  for (const char* name : {"id", "gml_id", "lokaalid", "fid"})
    if (defn.GetFieldIndex(name) >= 0) return name;
  return "";
}

BuildingSet read_ogr(const std::filesystem::path& path, const BuildingOptions& options,
                     std::unique_ptr<OGRSpatialReference>& srs) {
  const DatasetPtr ds = open_vector(path);
  OGRLayer& layer = *ds->GetLayer(0);
  if (const OGRSpatialReference* s = layer.GetSpatialRef()) srs.reset(s->Clone());
  BuildingSet set;
  set.from_ogr = true;
  OGRFeatureDefn& defn = *layer.GetLayerDefn();
  set.id_field = pick_id_field(defn, options.id_field, path);
  const int id_index = set.id_field.empty() ? -1 : defn.GetFieldIndex(set.id_field.c_str());
  const int ref_index =
      options.reference_field.empty() ? -1 : defn.GetFieldIndex(options.reference_field.c_str());
  layer.ResetReading();
  for (auto& feature : layer) {
    Building b;
    b.id = id_index >= 0 && feature->IsFieldSetAndNotNull(id_index)
               ? feature->GetFieldAsString(id_index)
               : std::to_string(feature->GetFID());
    const std::string where = fmt::format("{}: feature {}", path.string(), b.id);
    if (ref_index >= 0 && feature->IsFieldSetAndNotNull(ref_index)) {
      const double h = feature->GetFieldAsDouble(ref_index);
      if (std::isfinite(h)) b.reference_height_m = h;
    }
    const OGRGeometry* g = feature->GetGeometryRef();
    if (g == nullptr) fail("{} has no geometry", where);
    const auto type = wkbFlatten(g->getGeometryType());
    if (!g->Is3D() && (type == wkbPolygon || type == wkbMultiPolygon)) {
      append_plan_rings(*g, b.rings);
    } else {
      Faces faces;
      collect_faces(*g, faces);
      if (faces.faces.empty())
        fail("{} is a {}, not a polygon or surface", where, g->getGeometryName());
      if (!g->Is3D()) {
        for (const Face& face : faces.faces) {
          const OGRPolygon p = ogr_polygon(face);
          append_plan_rings(p, b.rings);
        }
      } else {
        outline_of(faces, where, b);
      }
    }
    if (b.rings.empty()) fail("{} has an empty polygon", where);
    set.buildings.push_back(std::move(b));
  }
  if (set.buildings.empty()) fail("{}: no features in the first layer", path.string());
  return set;
}

// ---- CityJSON ----------------------------------------------------------------------------

std::string crs_from_cityjson(const std::string& reference) {
  // "https://www.opengis.net/def/crs/EPSG/0/7415", "urn:ogc:def:crs:EPSG::7415", "EPSG:7415"
  const auto digits = reference.find_last_not_of("0123456789");
  if (reference.find("EPSG") == std::string::npos || digits == std::string::npos ||
      digits + 1 == reference.size())
    return reference;
  return "EPSG:" + reference.substr(digits + 1);
}

struct CityJsonReader {
  const nlohmann::json& doc;
  const std::filesystem::path& path;
  std::vector<Point3> vertices;

  Ring3 ring(const nlohmann::json& indices) const {
    Ring3 r;
    for (const auto& i : indices) {
      const std::size_t k = i.get<std::size_t>();
      if (k >= vertices.size())
        fail("{}: vertex index {} beyond the {} vertices", path.string(), k, vertices.size());
      r.push_back(vertices[k]);
    }
    return r;
  }
  Face face(const nlohmann::json& surface) const {
    Face f;
    for (const auto& r : surface) {
      Ring3 ring3 = ring(r);
      if (ring3.size() >= 3) f.push_back(std::move(ring3));
    }
    return f;
  }
  // The surfaces of one geometry with their semantic "is ground" flag.
  void add_geometry(const nlohmann::json& g, Faces& out) const {
    const std::string type = g.value("type", "");
    const nlohmann::json& boundaries = g.at("boundaries");
    const nlohmann::json* semantics = g.contains("semantics") ? &g["semantics"] : nullptr;
    const auto is_ground = [&](const nlohmann::json* value) {
      if (semantics == nullptr || value == nullptr || !value->is_number_unsigned()) return false;
      const auto& surfaces = (*semantics)["surfaces"];
      const std::size_t k = value->get<std::size_t>();
      return k < surfaces.size() && surfaces[k].value("type", "") == "GroundSurface";
    };
    const auto add_surfaces = [&](const nlohmann::json& surfaces, const nlohmann::json* values) {
      for (std::size_t s = 0; s < surfaces.size(); ++s) {
        Face f = face(surfaces[s]);
        if (f.empty()) continue;
        const nlohmann::json* v =
            values != nullptr && values->is_array() && s < values->size() ? &(*values)[s] : nullptr;
        out.faces.push_back(std::move(f));
        out.ground.push_back(is_ground(v));
      }
    };
    const nlohmann::json* values =
        semantics != nullptr && semantics->contains("values") ? &(*semantics)["values"] : nullptr;
    const auto sub = [](const nlohmann::json* v, std::size_t i) -> const nlohmann::json* {
      return v != nullptr && v->is_array() && i < v->size() ? &(*v)[i] : nullptr;
    };
    if (type == "MultiSurface" || type == "CompositeSurface") {
      add_surfaces(boundaries, values);
    } else if (type == "Solid") {
      for (std::size_t shell = 0; shell < boundaries.size(); ++shell)
        add_surfaces(boundaries[shell], sub(values, shell));
    } else if (type == "MultiSolid" || type == "CompositeSolid") {
      for (std::size_t solid = 0; solid < boundaries.size(); ++solid)
        for (std::size_t shell = 0; shell < boundaries[solid].size(); ++shell)
          add_surfaces(boundaries[solid][shell], sub(sub(values, solid), shell));
    }
  }
};

double number_attribute(const nlohmann::json& object, const std::string& name) {
  if (name.empty() || !object.contains("attributes")) return NAN;
  const auto& a = object["attributes"];
  if (!a.contains(name)) return NAN;
  if (a[name].is_number()) return a[name].get<double>();
  if (a[name].is_string()) {
    char* end = nullptr;
    const std::string text = a[name].get<std::string>();
    const double v = std::strtod(text.c_str(), &end);
    return end != text.c_str() && *end == '\0' ? v : NAN;
  }
  return NAN;
}

BuildingSet read_cityjson(const nlohmann::json& doc, const std::filesystem::path& path,
                          const BuildingOptions& options, std::string& crs) {
  const std::string version = doc.value("version", "");
  if (version != "1.0" && version != "1.1" && version != "2.0")
    fail("{}: CityJSON version \"{}\" is not 1.0, 1.1 or 2.0", path.string(), version);
  try {
    CityJsonReader reader{doc, path, {}};
    std::array<double, 3> scale{1, 1, 1}, translate{0, 0, 0};
    if (doc.contains("transform")) {
      for (int k = 0; k < 3; ++k) {
        scale[k] = doc["transform"]["scale"][k].get<double>();
        translate[k] = doc["transform"]["translate"][k].get<double>();
      }
    }
    for (const auto& v : doc.at("vertices"))
      reader.vertices.push_back({v[0].get<double>() * scale[0] + translate[0],
                                 v[1].get<double>() * scale[1] + translate[1],
                                 v[2].get<double>() * scale[2] + translate[2]});
    if (doc.contains("metadata") && doc["metadata"].contains("referenceSystem"))
      crs = crs_from_cityjson(doc["metadata"]["referenceSystem"].get<std::string>());
    const nlohmann::json& objects = doc.at("CityObjects");
    BuildingSet set;
    set.id_field = options.id_field;
    for (const auto& [key, object] : objects.items()) {
      if (object.value("type", "") != "Building") continue;
      Faces faces;
      for (const auto& g : object.value("geometry", nlohmann::json::array()))
        reader.add_geometry(g, faces);
      for (const auto& child : object.value("children", nlohmann::json::array())) {
        const std::string c = child.get<std::string>();
        if (objects.contains(c))
          for (const auto& g : objects[c].value("geometry", nlohmann::json::array()))
            reader.add_geometry(g, faces);
      }
      Building b;
      b.id = key;
      if (!options.id_field.empty() && object.contains("attributes") &&
          object["attributes"].contains(options.id_field))
        b.id = object["attributes"][options.id_field].is_string()
                   ? object["attributes"][options.id_field].get<std::string>()
                   : object["attributes"][options.id_field].dump();
      if (faces.faces.empty()) continue;  // an object with no geometry of its own or its parts'
      b.reference_height_m = number_attribute(object, options.reference_field);
      if (object.contains("attributes") && object["attributes"].is_object())
        for (const auto& [name, value] : object["attributes"].items())
          if (value.is_primitive() && !value.is_null())
            b.attributes.emplace_back(name,
                                      value.is_string() ? value.get<std::string>() : value.dump());
      outline_of(faces, fmt::format("{}: building {}", path.string(), key), b);
      set.buildings.push_back(std::move(b));
    }
    if (set.buildings.empty()) fail("{}: no Building with a geometry", path.string());
    return set;
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not a CityJSON file umbra can read: {}", path.string(), e.what());
  }
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// ---- CityGML 2.0 ----------------------------------------------------------------------
// GDAL's GML driver reads a CityGML building's attributes but not its lod2Solid when the solid
// refers to its faces by xlink (the Berlin sample, and most exports): its geometry comes back
// empty. So the surfaces are read here with GDAL's XML parser (cpl_minixml): GroundSurface
// polygons when the building has them, else every polygon of the building (walls and roofs
// too; outline_of keeps the lowest horizontal ones).

std::string local_name(const char* name) {
  const char* colon = std::strrchr(name, ':');
  return colon != nullptr ? colon + 1 : name;
}

const char* attribute(const CPLXMLNode* node, const char* local) {
  for (const CPLXMLNode* c = node->psChild; c != nullptr; c = c->psNext)
    if (c->eType == CXT_Attribute && local_name(c->pszValue) == local && c->psChild != nullptr)
      return c->psChild->pszValue;
  return nullptr;
}

std::string text_of(const CPLXMLNode* node) {
  std::string t;
  for (const CPLXMLNode* c = node->psChild; c != nullptr; c = c->psNext)
    if (c->eType == CXT_Text) t += c->pszValue;
  return t;
}

template <class Visit>
void for_each_element(const CPLXMLNode* node, const Visit& visit) {
  for (const CPLXMLNode* c = node->psChild; c != nullptr; c = c->psNext)
    if (c->eType == CXT_Element && visit(c)) for_each_element(c, visit);
}

Ring3 gml_ring(const CPLXMLNode* ring, const std::string& where) {
  Ring3 r;
  std::vector<double> v;
  int dimension = 3;
  for_each_element(ring, [&](const CPLXMLNode* e) {
    const std::string name = local_name(e->pszValue);
    if (name != "posList" && name != "pos") return true;
    if (const char* d = attribute(e, "srsDimension")) dimension = std::atoi(d);
    std::istringstream in(text_of(e));
    for (double x; in >> x;) v.push_back(x);
    return false;
  });
  if (dimension != 3 && dimension != 2) fail("{}: srsDimension {} is not 2 or 3", where, dimension);
  for (std::size_t i = 0; i + dimension <= v.size(); i += static_cast<std::size_t>(dimension))
    r.push_back({v[i], v[i + 1], dimension == 3 ? v[i + 2] : 0.0});
  if (r.size() > 1 && r.front() == r.back()) r.pop_back();
  return r;
}

// Every gml:Polygon under `node` (and its boundary surfaces) as faces.
void gml_polygons(const CPLXMLNode* node, bool ground, const std::string& where, Faces& out) {
  for_each_element(node, [&](const CPLXMLNode* e) {
    if (local_name(e->pszValue) != "Polygon") return true;
    Face face;
    for (const CPLXMLNode* c = e->psChild; c != nullptr; c = c->psNext) {
      if (c->eType != CXT_Element) continue;
      const std::string part = local_name(c->pszValue);
      if (part != "exterior" && part != "interior") continue;
      Ring3 r = gml_ring(c, where);
      if (r.size() >= 3) face.push_back(std::move(r));
    }
    if (!face.empty()) {
      out.faces.push_back(std::move(face));
      out.ground.push_back(ground);
    }
    return false;
  });
}

struct XmlCloser {
  void operator()(CPLXMLNode* n) const { CPLDestroyXMLNode(n); }
};

// The file's root when it is CityGML (a .gml or .xml whose root element is CityModel).
std::unique_ptr<CPLXMLNode, XmlCloser> citygml_document(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".gml" && ext != ".xml") return nullptr;
  std::unique_ptr<CPLXMLNode, XmlCloser> doc(CPLParseXMLFile(path.c_str()));
  if (!doc) fail("{}: not an XML file GDAL can parse", path.string());
  for (const CPLXMLNode* n = doc.get(); n != nullptr; n = n->psNext)
    if (n->eType == CXT_Element && local_name(n->pszValue) == "CityModel") return doc;
  return nullptr;
}

BuildingSet read_citygml(const CPLXMLNode* root, const std::filesystem::path& path,
                         const BuildingOptions& options, std::string& crs) {
  BuildingSet set;
  set.id_field = options.id_field.empty() ? "gml:id" : options.id_field;
  for (const CPLXMLNode* n = root; n != nullptr && crs.empty(); n = n->psNext)
    for_each_element(n, [&](const CPLXMLNode* e) {
      if (const char* srs = attribute(e, "srsName")) crs = crs_from_cityjson(srs);
      return crs.empty();
    });
  for (const CPLXMLNode* n = root; n != nullptr; n = n->psNext)
    for_each_element(n, [&](const CPLXMLNode* e) {
      if (local_name(e->pszValue) != "Building") return true;
      Building b;
      const char* gml_id = attribute(e, "id");
      b.id = gml_id != nullptr ? gml_id : std::to_string(set.buildings.size());
      const std::string where = fmt::format("{}: building {}", path.string(), b.id);
      // Its simple properties (function, roofType, measuredHeight, ...) as attributes.
      for (const CPLXMLNode* c = e->psChild; c != nullptr; c = c->psNext) {
        if (c->eType != CXT_Element) continue;
        bool leaf = true;
        for (const CPLXMLNode* g = c->psChild; g != nullptr; g = g->psNext)
          leaf = leaf && g->eType != CXT_Element;
        const std::string t = text_of(c);
        if (leaf && !t.empty()) b.attributes.emplace_back(local_name(c->pszValue), t);
      }
      Faces ground, all;
      for_each_element(e, [&](const CPLXMLNode* c) {
        const std::string name = local_name(c->pszValue);
        if (name == "GroundSurface") {
          gml_polygons(c, true, where, ground);
          return false;
        }
        if (!options.reference_field.empty() && name == options.reference_field) {
          char* end = nullptr;
          const std::string t = text_of(c);
          const double v = std::strtod(t.c_str(), &end);
          if (end != t.c_str() && std::isfinite(v)) b.reference_height_m = v;
        }
        if (!options.id_field.empty() && name == options.id_field) b.id = text_of(c);
        return true;
      });
      gml_polygons(e, false, where, all);
      if (all.faces.empty()) return false;  // no geometry of its own or its parts'
      outline_of(ground.faces.empty() ? all : ground, where, b);
      set.buildings.push_back(std::move(b));
      return false;  // its BuildingParts belong to it
    });
  if (set.buildings.empty()) fail("{}: no Building with a polygon", path.string());
  return set;
}

// ---- the frame -------------------------------------------------------------------------

void place_in_frame(BuildingSet& set, std::unique_ptr<OGRSpatialReference> source,
                    const BuildingOptions& options, const std::filesystem::path& path) {
  std::vector<std::array<double, 2>*> points;
  for (Building& b : set.buildings)
    for (auto& r : b.rings)
      for (auto& p : r) points.push_back(&p);
  set.crs_wkt = place_points_in_frame(source.get(), options.crs, points, path,
                                      "the footprints' CRS with --crs");
}

// The parsed document when the file is CityJSON (a .json or .cityjson whose "type" is
// "CityJSON"), else null.
nlohmann::json cityjson_document(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext != ".json" && ext != ".cityjson" && ext != ".jsonl") return nullptr;
  std::ifstream in(path);
  nlohmann::json doc = nlohmann::json::parse(in, nullptr, false);
  if (doc.is_discarded()) fail("{}: not valid JSON", path.string());
  if (!doc.is_object() || doc.value("type", "") != "CityJSON") return nullptr;
  return doc;
}

}  // namespace

void write_buildings_geojson(const std::filesystem::path& path, const BuildingSet& set,
                             const std::string& field, const std::vector<double>& values) {
  ensure_gdal_registered();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GeoJSON");
  if (driver == nullptr) fail("{}: this GDAL has no GeoJSON driver", path.string());
  OutputFile file(path);
  {
    DatasetPtr out(driver->Create(file.temp_path().c_str(), 0, 0, 0, GDT_Unknown, nullptr));
    if (!out) fail("{}: cannot create the GeoJSON file", path.string());
    OGRSpatialReference srs;
    srs.importFromWkt(set.crs_wkt.c_str());
    OGRLayer* layer = out->CreateLayer("buildings", &srs, wkbMultiPolygon, nullptr);
    if (layer == nullptr) fail("{}: cannot create its layer", path.string());
    std::vector<std::string> names{"id"};
    for (const Building& b : set.buildings)
      for (const auto& [name, value] : b.attributes)
        if (name != field && std::find(names.begin(), names.end(), name) == names.end())
          names.push_back(name);
    for (const std::string& name : names) {
      OGRFieldDefn text(name.c_str(), OFTString);
      layer->CreateField(&text);
    }
    OGRFieldDefn real(field.c_str(), OFTReal);
    layer->CreateField(&real);
    for (std::size_t f = 0; f < set.buildings.size(); ++f) {
      const Building& b = set.buildings[f];
      OGRFeature feature(layer->GetLayerDefn());
      feature.SetField("id", b.id.c_str());
      for (const auto& [name, value] : b.attributes)
        if (name != field) feature.SetField(name.c_str(), value.c_str());
      if (std::isfinite(values[f])) feature.SetField(field.c_str(), values[f]);
      OGRMultiPolygon geometry;
      for (const auto& polygon : polygons_of(b.rings)) {
        const OGRPolygon p = ogr_polygon(polygon);
        geometry.addGeometry(&p);
      }
      feature.SetGeometry(&geometry);
      if (layer->CreateFeature(&feature) != OGRERR_NONE)
        fail("{}: cannot write building {}", path.string(), b.id);
    }
  }
  file.commit();
}

BuildingSet read_buildings(const std::filesystem::path& path, const BuildingOptions& options) {
  if (!std::filesystem::is_regular_file(path) && !std::filesystem::is_directory(path))
    fail("{}: no such file", path.string());
  std::unique_ptr<OGRSpatialReference> srs;
  BuildingSet set;
  if (const nlohmann::json doc = cityjson_document(path); !doc.is_null()) {
    std::string crs;
    set = read_cityjson(doc, path, options, crs);
    if (!crs.empty()) {
      srs = std::make_unique<OGRSpatialReference>();
      if (srs->SetFromUserInput(crs.c_str()) != OGRERR_NONE)
        fail("{}: referenceSystem '{}' is not a CRS GDAL knows", path.string(), crs);
    }
  } else if (const auto gml = citygml_document(path)) {
    std::string crs;
    set = read_citygml(gml.get(), path, options, crs);
    if (!crs.empty()) {
      srs = std::make_unique<OGRSpatialReference>();
      if (srs->SetFromUserInput(crs.c_str()) != OGRERR_NONE)
        fail("{}: srsName '{}' is not a CRS GDAL knows", path.string(), crs);
    }
  } else {
    set = read_ogr(path, options, srs);
  }
  place_in_frame(set, std::move(srs), options, path);
  return set;
}

std::vector<std::uint8_t> inside_buildings_mask(const std::filesystem::path& path,
                                                const Georef& grid) {
  BuildingOptions read;
  read.crs = grid.crs_wkt;
  std::vector<PlanPolygon> polygons;
  for (const Building& b : read_buildings(path, read).buildings)
    polygons.push_back(make_plan_polygon(b.rings));
  return inside_mask(grid, polygons);
}

}  // namespace umbra::raster

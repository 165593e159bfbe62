#include "mapping/roadside_outputs.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/log.hpp"
#include "core/output_file.hpp"
#include "raster/gdal_io.hpp"
#include "raster/polygon_features.hpp"
#include "sampling/charts.hpp"

namespace umbra::mapping {
namespace {

std::string cuboid_id(const Cuboid& c, std::size_t index) {
  return fmt::format("{}{}", c.side == RoadSide::left ? 'L' : 'R', index + 1);
}

// The eight corners of a cuboid: footprint at the ground, then at the roof.
std::vector<std::array<double, 3>> cuboid_corners(const Cuboid& c, const Road& road,
                                                  const RoadsideParameters& p, double ground) {
  std::vector<std::array<double, 3>> v;
  const auto foot = cuboid_footprint(c, road, p);
  for (double z : {ground, ground + c.height_m})
    for (const PlanPoint& q : foot) v.push_back({q[0], q[1], z});
  return v;
}

// The six faces of the corners above, each counter-clockwise seen from outside.
constexpr int kCuboidFaces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                    {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};

}  // namespace

void write_roadside_profile_csv(const std::filesystem::path& path, const RoadsideModel& model,
                                const Road& road) {
  write_text_file(path, [&](std::ostream& out) {
    out << "side,s_m,height_m,violations,constraints\n";
    for (const SideProfile& prof : model.profiles) {
      const double chainage = road.segments()[prof.segment].chainage_m;
      for (std::size_t k = 0; k < prof.cells.size(); ++k) {
        const CellHeight& c = prof.cells[k];
        const double centre = chainage + 0.5 * (prof.cell_start(k) + prof.cell_end(k));
        out << fmt::format("{},{:.2f},{},{},{}\n", road_side_name(prof.side), centre,
                           std::isfinite(c.height_m) ? fmt::format("{:.2f}", c.height_m) : "",
                           c.violations, c.constraints);
      }
    }
  });
}

std::vector<PlanPoint> cuboid_footprint(const Cuboid& c, const Road& road,
                                        const RoadsideParameters& p) {
  const double sign = c.side == RoadSide::left ? 1.0 : -1.0;
  const double near = sign * 0.5 * p.road_width_m, far = sign * (0.5 * p.road_width_m + p.depth_m);
  std::vector<PlanPoint> ring{
      road.point(c.segment, c.s_start_m, near), road.point(c.segment, c.s_end_m, near),
      road.point(c.segment, c.s_end_m, far), road.point(c.segment, c.s_start_m, far)};
  if (c.side == RoadSide::right) std::reverse(ring.begin(), ring.end());
  return ring;
}

void write_cuboids_vector(const std::filesystem::path& path, const RoadsideModel& model,
                          const Road& road, const RoadsideParameters& p) {
  raster::PolygonLayer layer;
  layer.name = "cuboids";
  layer.crs_wkt = model.crs_wkt;
  layer.text_fields = {"id", "side"};
  layer.integer_fields = {"segment", "cells", "violations", "constraints"};
  layer.real_fields = {"height_m", "length_m", "depth_m", "s_start_m", "s_end_m", "ground_m"};
  for (std::size_t i = 0; i < model.cuboids.size(); ++i) {
    const Cuboid& c = model.cuboids[i];
    raster::PolygonFeature f;
    raster::Ring ring;
    for (const PlanPoint& q : cuboid_footprint(c, road, p)) ring.push_back(q);
    f.rings.push_back(std::move(ring));
    f.texts = {cuboid_id(c, i), road_side_name(c.side)};
    f.integers = {static_cast<long long>(c.segment), c.cells, c.violations, c.constraints};
    const double chainage = road.segments()[c.segment].chainage_m;
    f.reals = {c.height_m,           c.s_end_m - c.s_start_m, p.depth_m, chainage + c.s_start_m,
               chainage + c.s_end_m, model.ground_m};
    layer.features.push_back(std::move(f));
  }
  raster::write_polygon_layer(path, layer);
}

void write_cuboids_cityjson(const std::filesystem::path& path, const RoadsideModel& model,
                            const Road& road, const RoadsideParameters& p) {
  constexpr double kScale = 0.001;
  std::vector<std::array<double, 3>> vertices;
  nlohmann::json objects = nlohmann::json::object();
  for (std::size_t i = 0; i < model.cuboids.size(); ++i) {
    const Cuboid& c = model.cuboids[i];
    const auto corners = cuboid_corners(c, road, p, model.ground_m);
    const auto base = static_cast<int>(vertices.size());
    vertices.insert(vertices.end(), corners.begin(), corners.end());
    nlohmann::json shell = nlohmann::json::array();
    for (const auto& face : kCuboidFaces) {
      nlohmann::json ring = nlohmann::json::array();
      for (int k : face) ring.push_back(base + k);
      shell.push_back(nlohmann::json::array({ring}));
    }
    objects[cuboid_id(c, i)] = {
        {"type", "Building"},
        {"attributes",
         {{"measuredHeight", std::round(c.height_m * 100) / 100},
          {"side", road_side_name(c.side)},
          {"length_m", std::round((c.s_end_m - c.s_start_m) * 100) / 100},
          {"violations", c.violations},
          {"constraints", c.constraints}}},
        {"geometry",
         nlohmann::json::array(
             {{{"type", "Solid"}, {"lod", "1"}, {"boundaries", nlohmann::json::array({shell})}}})}};
  }
  std::array<double, 3> origin{0, 0, 0};
  if (!vertices.empty()) {
    origin = vertices.front();
    for (const auto& v : vertices)
      for (int k = 0; k < 3; ++k) origin[k] = std::min(origin[k], v[k]);
    for (double& o : origin) o = std::floor(o);
  }
  nlohmann::json verts = nlohmann::json::array();
  for (const auto& v : vertices) {
    nlohmann::json q = nlohmann::json::array();
    for (int k = 0; k < 3; ++k) q.push_back(std::llround((v[k] - origin[k]) / kScale));
    verts.push_back(q);
  }
  nlohmann::json doc = {
      {"type", "CityJSON"},
      {"version", "2.0"},
      {"transform",
       {{"scale", {kScale, kScale, kScale}}, {"translate", {origin[0], origin[1], origin[2]}}}},
      {"CityObjects", objects},
      {"vertices", verts}};
  if (const auto epsg = raster::crs_epsg_code(model.crs_wkt))
    doc["metadata"] = {
        {"referenceSystem", fmt::format("https://www.opengis.net/def/crs/EPSG/0/{}", *epsg)}};
  else
    log::warn("{}: the frame has no EPSG code; the CityJSON names no referenceSystem",
              path.string());
  write_text_file(path, [&](std::ostream& out) { out << doc.dump() << '\n'; });
}

void write_cuboids_obj(const std::filesystem::path& path, const RoadsideModel& model,
                       const Road& road, const RoadsideParameters& p) {
  // Vertices relative to the road's first point: viewers read OBJ coordinates as floats.
  const PlanPoint origin = road.segments().front().start;
  write_text_file(path, [&](std::ostream& out) {
    out << fmt::format("# umbra roadside: {} cuboids, origin x={:.3f} y={:.3f} z={:.3f}\n",
                       model.cuboids.size(), origin[0], origin[1], model.ground_m);
    int base = 1;
    for (std::size_t i = 0; i < model.cuboids.size(); ++i) {
      const Cuboid& c = model.cuboids[i];
      out << "o " << cuboid_id(c, i) << '\n';
      for (const auto& v : cuboid_corners(c, road, p, 0.0))
        out << fmt::format("v {:.3f} {:.3f} {:.3f}\n", v[0] - origin[0], v[1] - origin[1], v[2]);
      for (const auto& face : kCuboidFaces)
        out << fmt::format("f {} {} {} {}\n", base + face[0], base + face[1], base + face[2],
                           base + face[3]);
      base += 8;
    }
  });
}

void write_roadside_plot_png(const std::filesystem::path& path, const RoadsideModel& model,
                             const Road& road) {
  std::vector<sampling::Panel> panels(2);
  double top = 10;
  for (const SideProfile& prof : model.profiles)
    for (const CellHeight& c : prof.cells)
      if (std::isfinite(c.height_m)) top = std::max(top, c.height_m);
  for (int side = 0; side < 2; ++side) {
    sampling::Panel& panel = panels[side];
    panel.title = fmt::format("{} side of the road", side == 0 ? "left" : "right");
    panel.x_label = "distance along the road (m)";
    panel.y_label = "building height (m)";
    panel.x_max = road.length_m();
    panel.y_max = top * 1.1;
    sampling::Series cells{"cell height", {}, {}, {120, 150, 200}, true};
    sampling::Series cuboids{"cuboid", {}, {}, {200, 40, 40}};
    for (const SideProfile& prof : model.profiles) {
      if (static_cast<int>(prof.side) != side) continue;
      const double chainage = road.segments()[prof.segment].chainage_m;
      for (std::size_t k = 0; k < prof.cells.size(); ++k) {
        cells.x.push_back(chainage + 0.5 * (prof.cell_start(k) + prof.cell_end(k)));
        cells.y.push_back(prof.cells[k].height_m);
      }
    }
    for (const Cuboid& c : model.cuboids) {
      if (static_cast<int>(c.side) != side) continue;
      const double chainage = road.segments()[c.segment].chainage_m;
      cuboids.x.insert(cuboids.x.end(),
                       {chainage + c.s_start_m, chainage + c.s_start_m, chainage + c.s_end_m,
                        chainage + c.s_end_m, chainage + c.s_end_m});
      cuboids.y.insert(cuboids.y.end(), {0, c.height_m, c.height_m, 0, NAN});
    }
    panel.series = {std::move(cells), std::move(cuboids)};
  }
  sampling::write_chart_png(path, "Road-side building model (cells and merged cuboids)", panels, 1);
}

}  // namespace umbra::mapping

#pragma once
// The road-side model's products (`umbra roadside`): the per-cell height profile as CSV and as a
// two-panel PNG (seed 002, Fig. 5: both sides of the road), and the cuboids as polygons with
// heights (GeoJSON / GeoPackage), CityJSON 2.0 LOD1 solids and a Wavefront OBJ.
#include <filesystem>
#include <span>
#include <string>

#include "mapping/roadside_solver.hpp"

namespace umbra::mapping {

// side,s_m,height_m,violations,constraints: s_m the chainage of the cell centre along the whole
// road, height_m empty for a cell no constraint reached and 0 for no building.
void write_roadside_profile_csv(const std::filesystem::path& path, const RoadsideModel& model,
                                const Road& road);

// The cuboid's footprint, counter-clockwise: from the facade (W0/2 off the centre line) to W1
// behind it.
std::vector<PlanPoint> cuboid_footprint(const Cuboid& c, const Road& road,
                                        const RoadsideParameters& p);

void write_cuboids_vector(const std::filesystem::path& path, const RoadsideModel& model,
                          const Road& road, const RoadsideParameters& p);
void write_cuboids_cityjson(const std::filesystem::path& path, const RoadsideModel& model,
                            const Road& road, const RoadsideParameters& p);
void write_cuboids_obj(const std::filesystem::path& path, const RoadsideModel& model,
                       const Road& road, const RoadsideParameters& p);
void write_roadside_plot_png(const std::filesystem::path& path, const RoadsideModel& model,
                             const Road& road);

}  // namespace umbra::mapping

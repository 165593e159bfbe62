add_executable(sem_bench sem_bench.cpp)
target_link_libraries(sem_bench PRIVATE umbra_raster benchmark::benchmark TBB::tbb umbra_options)
target_compile_definitions(sem_bench PRIVATE UMBRA_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

# Helpers of the r.horizon comparison (bench/rhorizon_compare.sh).
add_executable(pick_street_points pick_street_points.cpp)
target_link_libraries(pick_street_points PRIVATE umbra_raster CLI11::CLI11 umbra_options)
add_executable(compare_horizons compare_horizons.cpp)
target_link_libraries(compare_horizons PRIVATE umbra_raster CLI11::CLI11
                                               nlohmann_json::nlohmann_json umbra_options)
add_executable(sweep_vs_march sweep_vs_march.cpp)
target_link_libraries(sweep_vs_march PRIVATE umbra_raster umbra_options)
# Input of the visibility timing (bench/visibility_bench.sh).
add_executable(make_visibility_input make_visibility_input.cpp)
target_link_libraries(make_visibility_input PRIVATE umbra_gnss GDAL::GDAL umbra_options)
add_executable(gnss_parse_bench gnss_parse_bench.cpp)
target_link_libraries(gnss_parse_bench PRIVATE umbra_gnss umbra_options)
add_executable(simulate_bench simulate_bench.cpp)
target_link_libraries(simulate_bench PRIVATE umbra_sim TBB::tbb fmt::fmt umbra_options)
# umbra's voxel ray accumulation against liboctomap (docs/benchmarks.md).
find_package(octomap REQUIRED)
add_executable(voxel_vs_octomap voxel_vs_octomap.cpp)
target_link_libraries(voxel_vs_octomap PRIVATE umbra_voxel ${OCTOMAP_LIBRARIES} TBB::tbb CLI11::CLI11
                      umbra_options)
target_include_directories(voxel_vs_octomap SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})
add_executable(voxel_eval voxel_eval.cpp)
target_link_libraries(voxel_eval PRIVATE umbra_raster CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt umbra_options)
add_executable(voxel_city_rays voxel_city_rays.cpp)
target_link_libraries(voxel_city_rays PRIVATE umbra_raster CLI11::CLI11 fmt::fmt umbra_options)
add_executable(street_loop street_loop.cpp)
target_link_libraries(street_loop PRIVATE umbra_raster CLI11::CLI11 fmt::fmt umbra_options)
add_executable(heights_eval heights_eval.cpp)
target_link_libraries(heights_eval PRIVATE umbra_mapping umbra_raster CLI11::CLI11 fmt::fmt umbra_options)
add_executable(shadow_eval shadow_eval.cpp)
target_link_libraries(shadow_eval PRIVATE umbra_gnss umbra_raster CLI11::CLI11 fmt::fmt umbra_options)
add_executable(context_scenes context_scenes.cpp)
target_link_libraries(context_scenes PRIVATE umbra_core CLI11::CLI11 fmt::fmt umbra_options)
add_executable(shadowmatch_bench shadowmatch_bench.cpp)
target_link_libraries(shadowmatch_bench PRIVATE umbra_positioning CLI11::CLI11 fmt::fmt umbra_options)

add_executable(roadside_eval roadside_eval.cpp)
target_link_libraries(roadside_eval PRIVATE umbra_mapping umbra_raster CLI11::CLI11 fmt::fmt umbra_options)
# Tiles crossed per ray of a voxel run, per tile size (docs/scale.md, issue 15 part 4).
add_executable(tile_crossings tile_crossings.cpp)
target_link_libraries(tile_crossings PRIVATE umbra_voxel CLI11::CLI11 fmt::fmt umbra_options)
# The footprint crossing kernel's grid against testing every footprint (docs/heights.md).
add_executable(crossing_grid crossing_grid.cpp)
target_link_libraries(crossing_grid PRIVATE umbra_kernels fmt::fmt umbra_options)

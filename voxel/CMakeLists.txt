# The voxel module: the sparse brick map, OctoMap-compatible keys and traversal, sensor models,
# ray accumulation through the kernel registry, OctoMap I/O (the only place that includes
# OctoMap), height rasters and per-footprint heights.
find_package(octomap REQUIRED)
find_package(ZLIB REQUIRED)
add_library(umbra_voxel
  octomap_ray.cpp
  brick_index.cpp
  brick_map.cpp
  tile_file.cpp
  tile_store.cpp
  voxel_map_dir.cpp
  map_volume.cpp
  voxel_map.cpp
  sensor_model.cpp
  rays.cpp
  batch_builder.cpp
  noisy_or_batches.cpp
  accumulate.cpp
  tile_sweep.cpp
  tile_groups.cpp
  octomap_io.cpp
  height_raster.cpp
  entropy_raster.cpp
  footprint_heights.cpp
  footprint_roofs.cpp
  sensor_fit.cpp
  ranks.cpp
  rank_job.cpp
  voxel_job.cpp
  voxel_bench.cpp)
target_link_libraries(umbra_voxel PUBLIC umbra_core umbra_kernels umbra_raster umbra_gnss
  PRIVATE umbra_options umbra_sampling ${OCTOMAP_LIBRARIES} ZLIB::ZLIB nlohmann_json::nlohmann_json Eigen3::Eigen)
target_include_directories(umbra_voxel SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

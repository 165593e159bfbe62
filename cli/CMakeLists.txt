add_executable(umbra main.cpp global_options.cpp cmd_sem.cpp cmd_convert.cpp cmd_info.cpp
                     cmd_devices.cpp cmd_bench.cpp cmd_obs.cpp cmd_visibility.cpp cmd_skyplot.cpp
                     cmd_simulate.cpp cmd_sampling.cpp cmd_voxel.cpp cmd_heights.cpp cmd_context.cpp cmd_shadowmatch.cpp cmd_tiles.cpp cmd_roadside.cpp
                     sem_flags.cpp orbit_loading.cpp sem_plans.cpp cmd_mosaic.cpp)
target_link_libraries(umbra PRIVATE umbra_raster umbra_gnss umbra_sim umbra_sampling umbra_voxel umbra_mapping umbra_positioning CLI11::CLI11 nlohmann_json::nlohmann_json
                                    umbra_options)
set_target_properties(umbra PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# CLI11 2.1 is header-only with every function inline: each file that includes it generates all
# of CLI11 again (~10 s a file at -O3). Two unity batches (one per core) do that twice, not 21x.
set_target_properties(umbra PROPERTIES UNITY_BUILD_BATCH_SIZE 11)

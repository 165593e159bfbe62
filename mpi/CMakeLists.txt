# umbra-mpi: `umbra voxel` over MPI ranks (docs/scale.md). Built where an MPI with C++ support is
# found (Debian: libopenmpi-dev); the umbra binary itself never links MPI.
find_package(MPI COMPONENTS CXX)
if(NOT MPI_CXX_FOUND)
  message(STATUS "umbra-mpi: no MPI found (apt-get install libopenmpi-dev openmpi-bin): not built")
  return()
endif()
add_executable(umbra-mpi main.cpp mpi_rank_group.cpp ${PROJECT_SOURCE_DIR}/cli/global_options.cpp
                         ${PROJECT_SOURCE_DIR}/cli/cmd_voxel.cpp
                         ${PROJECT_SOURCE_DIR}/cli/orbit_loading.cpp)
target_link_libraries(umbra-mpi PRIVATE umbra_voxel umbra_raster umbra_gnss MPI::MPI_CXX
                                        CLI11::CLI11 nlohmann_json::nlohmann_json umbra_options)
set_target_properties(umbra-mpi PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
                                           UNITY_BUILD OFF)

# The voxel module: the sparse brick map, OctoMap-compatible keys and traversal, the update
# rules. OctoMap is needed only here: as the oracle of the `octomap` mode in the tests, and next
# for .bt/.ot I/O.
find_package(octomap REQUIRED)
add_library(umbra_voxel octomap_ray.cpp brick_map.cpp)
target_link_libraries(umbra_voxel PUBLIC umbra_core PRIVATE umbra_options)

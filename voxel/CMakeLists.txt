# OctoMap is needed only here (its .bt/.ot I/O and the OctoMap-compatible mode's oracle).
find_package(octomap REQUIRED)
add_library(umbra_voxel INTERFACE)
target_link_libraries(umbra_voxel INTERFACE umbra_gnss octomap)

# The positioning module (seed 001): environmental context detection with the paper's HMM;
# shadow matching on building boundaries from the SEM kernel or from packed map tiles.
add_library(umbra_positioning
  context_model.cpp
  context_hmm.cpp
  context_epochs.cpp
  context_logs.cpp
  context_plot.cpp
  building_boundaries.cpp
  shadow_matching.cpp
  map_tiles.cpp)
target_link_libraries(umbra_positioning
  PUBLIC umbra_core umbra_gnss umbra_raster umbra_kernels
  PRIVATE GDAL::GDAL umbra_options umbra_sampling nlohmann_json::nlohmann_json opencv_core opencv_imgproc)
target_include_directories(umbra_positioning PRIVATE ${OpenCV_INCLUDE_DIRS})

add_library(umbra_raster
  gdal_io.cpp
  points.cpp
  sem_products.cpp
  sem_points.cpp
  target_mask.cpp
  sem_bulk.cpp
  sem_batches.cpp
  bulk_budget.cpp
  kernel_bench.cpp
  bulk_writers.cpp
  sem_cube.cpp
  skyplot.cpp
  png_render.cpp
  synthetic_city.cpp
  visible_satellites.cpp
  footprints.cpp
  footprint_geometry.cpp
  building_footprints.cpp
  footprint_cells.cpp
  vector_frame.cpp
  road_line.cpp
  polygon_features.cpp
  sem_plan.cpp)
target_link_libraries(umbra_raster
  PUBLIC umbra_kernels
  PRIVATE GDAL::GDAL
  PRIVATE umbra_options Eigen3::Eigen opencv_core opencv_imgproc nlohmann_json::nlohmann_json)
target_include_directories(umbra_raster PRIVATE ${OpenCV_INCLUDE_DIRS})

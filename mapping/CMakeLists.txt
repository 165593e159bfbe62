# The mapping module: building heights from the signals that cross footprints (seed 000):
# footprints from OGR and CityJSON, the footprint crossing kernel's signals, composite images
# and edges (OpenCV), the univariate estimators (Eigen), the 4PL-B baseline, and their outputs;
# the voxel baseline read from a voxel map (voxel/); and the road-side cuboid model from classified signals (seed 002).
add_library(umbra_mapping


  footprint_signals.cpp
  height_samples.cpp
  curve_peaks.cpp
  logistic_curve.cpp
  lowess.cpp
  regression_spline.cpp
  savitzky_golay.cpp
  composite_image.cpp
  building_heights.cpp
  voxel_baseline.cpp
  joint_clutter.cpp
  joint_evidence.cpp
  joint_roofs.cpp
  crossing_bench.cpp
  height_outputs.cpp
  height_plots.cpp
  road_geometry.cpp
  signal_classes.cpp
  roadside_constraints.cpp
  roadside_solver.cpp
  roadside_outputs.cpp)
target_link_libraries(umbra_mapping
  PUBLIC umbra_core umbra_kernels umbra_raster umbra_gnss umbra_voxel
  PRIVATE umbra_options umbra_sampling TBB::tbb Eigen3::Eigen opencv_core opencv_imgproc
          nlohmann_json::nlohmann_json)
target_include_directories(umbra_mapping PRIVATE ${OpenCV_INCLUDE_DIRS})

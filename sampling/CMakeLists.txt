# Sample-size metrics and the sampling-efficiency study of the 3D-mapping paper.
add_library(umbra_sampling metrics.cpp logistic.cpp four_pl.cpp study.cpp charts.cpp study_report.cpp)
target_link_libraries(umbra_sampling PUBLIC umbra_sim PRIVATE umbra_options Eigen3::Eigen nlohmann_json::nlohmann_json
                      opencv_core opencv_imgproc)
target_include_directories(umbra_sampling PRIVATE ${OpenCV_INCLUDE_DIRS})

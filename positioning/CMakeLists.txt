# The positioning module (seed 001): environmental context detection with the paper's HMM;
# shadow matching and map tiles are to follow on the same grids.
add_library(umbra_positioning
  context_model.cpp
  context_hmm.cpp
  context_epochs.cpp
  context_logs.cpp
  context_plot.cpp)
target_link_libraries(umbra_positioning
  PUBLIC umbra_core umbra_gnss
  PRIVATE umbra_options umbra_sampling nlohmann_json::nlohmann_json)

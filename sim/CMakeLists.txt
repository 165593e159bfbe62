# The signal simulator: receivers, sky, signal model and the SEM-based truth.
add_library(umbra_sim signal_model.cpp receivers.cpp simulator.cpp)
target_link_libraries(umbra_sim PUBLIC umbra_gnss PRIVATE umbra_options nlohmann_json::nlohmann_json)

add_library(umbra_core log.cpp progress.cpp csv.cpp output_file.cpp printable.cpp line_reader.cpp)
target_include_directories(umbra_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(umbra_core PUBLIC fmt::fmt PRIVATE umbra_options)

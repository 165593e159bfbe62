add_library(umbra_core allocator_tuning.cpp log.cpp progress.cpp csv.cpp output_file.cpp printable.cpp line_reader.cpp data_dir.cpp)
target_include_directories(umbra_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(umbra_core PUBLIC fmt::fmt PRIVATE umbra_options)
# The last resort of data_dir(): the source tree this build came from.
set_source_files_properties(data_dir.cpp PROPERTIES COMPILE_DEFINITIONS
                            UMBRA_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")

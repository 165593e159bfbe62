#pragma once
// Where the bundled sample data lives: $UMBRA_DATA_DIR if set; else beside the executable
// (EXE_DIR/../share/umbra/data for an installed umbra, EXE_DIR/../data and EXE_DIR/data for a
// build folder inside the source tree); else the source tree's data/ it was built from.
#include <filesystem>
#include <string>

namespace umbra {

std::filesystem::path data_dir();

// data_dir() / relative, with an error naming what to set (or `alternative`, the flag that
// does without it) when it is missing.
std::filesystem::path bundled_file(const std::string& relative, const std::string& alternative);

}  // namespace umbra

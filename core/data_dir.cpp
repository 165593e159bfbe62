#include "core/data_dir.hpp"

#include <cstdlib>
#include <system_error>

#include "core/error.hpp"

namespace umbra {

std::filesystem::path data_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("UMBRA_DATA_DIR"); env != nullptr && *env != '\0') return env;
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (!error) {
    const fs::path dir = exe.parent_path();
    for (const fs::path& candidate :
         {dir / "../share/umbra/data", dir / "../data", dir / "data", dir / "../../data"})
      if (fs::is_directory(candidate / "gnss", error))
        return fs::weakly_canonical(candidate, error);
  }
#ifdef UMBRA_SOURCE_DATA_DIR
  return UMBRA_SOURCE_DATA_DIR;
#else
  return "data";
#endif
}

std::filesystem::path bundled_file(const std::string& relative, const std::string& alternative) {
  const std::filesystem::path path = data_dir() / relative;
  if (!std::filesystem::exists(path))
    fail(
        "{}: the bundled sample file is missing (set UMBRA_DATA_DIR to umbra's data/ folder, or "
        "{})",
        path.string(), alternative);
  return path;
}

}  // namespace umbra

#include "raster/output_file.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <system_error>

#include "core/error.hpp"

namespace umbra::raster {

OutputFile::OutputFile(std::filesystem::path target) : target_(std::move(target)) {
  static std::atomic<int> counter{0};
  std::filesystem::path dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  if (!std::filesystem::is_directory(dir))
    fail("{}: output folder '{}' does not exist", target_.string(), dir.string());
  // Keep the extension: GDAL drivers and sidecar files go by it.
  temp_ = dir / fmt::format(".{}.{}-{}.tmp{}", target_.stem().string(), getpid(), counter++,
                            target_.extension().string());
}

OutputFile::~OutputFile() {
  if (committed_) return;
  std::error_code ignored;
  std::filesystem::remove(temp_, ignored);
  std::filesystem::remove(temp_.string() + ".aux.xml", ignored);
}

void OutputFile::commit() {
  std::error_code error;
  std::filesystem::rename(temp_, target_, error);
  if (error)
    fail("{}: could not move the finished output into place: {}", target_.string(),
         error.message());
  std::filesystem::remove(temp_.string() + ".aux.xml", error);
  committed_ = true;
}

void write_text_file(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& write) {
  OutputFile file(path);
  std::ofstream out(file.temp_path(), std::ios::binary);
  if (!out) fail("{}: cannot write", path.string());
  write(out);
  out.close();
  if (!out) fail("{}: write failed (disk full?)", path.string());
  file.commit();
}

}  // namespace umbra::raster

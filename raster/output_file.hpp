#pragma once
// Outputs are written to a temporary file beside the target and renamed into place when
// complete, so an interrupted or failed run never leaves a truncated output.
#include <filesystem>
#include <string>

namespace umbra::raster {

class OutputFile {
 public:
  explicit OutputFile(std::filesystem::path target);
  ~OutputFile();  // removes the temporary file unless commit() ran
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  void commit();  // atomically replaces the target

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  bool committed_ = false;
};

}  // namespace umbra::raster

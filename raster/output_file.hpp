#pragma once
// Outputs are written to a temporary file beside the target and renamed into place when
// complete, so an interrupted or failed run never leaves a truncated output.
#include <filesystem>
#include <functional>
#include <ostream>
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

// A text output (CSV, JSON) written by `write` into the temporary file and renamed into place
// once the stream is flushed without error; throws naming the file otherwise.
void write_text_file(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& write);

}  // namespace umbra::raster

#pragma once
// Every output goes through here. A regular file is written to a temporary file beside the
// target and renamed into place when complete, so an interrupted or failed run never leaves a
// truncated output (SIGINT, SIGTERM and SIGHUP remove the temporary files of the process). A FIFO
// or character device (also behind a symbolic link) is written directly: renaming over it would
// replace it. A link to a regular file is followed, so the link stays a link. "-" is stdout.
#include <filesystem>
#include <functional>
#include <ostream>
#include <span>
#include <string>

namespace umbra {

enum class OutputMedium {
  text,     // CSV, JSON: may be streamed to stdout, a FIFO or a character device
  seekable  // GeoTIFF, PNG: GDAL needs a regular file it can seek in
};

class OutputFile {
 public:
  // Throws umbra::Error naming the target when it cannot be written as asked.
  explicit OutputFile(std::filesystem::path target, OutputMedium medium = OutputMedium::seekable);
  ~OutputFile();  // removes the temporary file unless commit() ran
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  // Where to write: the temporary file, or the target itself when it is written directly.
  const std::filesystem::path& temp_path() const { return temp_; }
  const std::filesystem::path& target() const { return target_; }
  bool is_stdout() const { return to_stdout_; }
  bool direct() const { return direct_; }
  void commit();  // atomically replaces the target (a no-op for direct outputs)

 private:
  std::filesystem::path target_;
  std::filesystem::path temp_;
  int cleanup_slot_ = -1;
  bool to_stdout_ = false;
  bool direct_ = false;
  bool committed_ = false;
};

// Refuses "-", a FIFO or a device as a GeoTIFF/PNG output, before any work (OutputFile would
// refuse it only when the output is opened).
void check_seekable_output(const std::string& path, const std::string& flag);

// A text output (CSV, JSON) written by `write` and moved into place once the stream is flushed
// without error; throws naming the file otherwise. "-" writes to stdout.
void write_text_file(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& write);

// One file a command reads or writes, with the flag that named it (for the error message).
struct NamedPath {
  std::string flag;  // "--svf", "DSM", "-o"
  std::string path;
};

// Refuses, before any work, an output that is the same file as an input (hard links and links
// included) or as another output of the same run: one line naming both flags. Empty paths are
// skipped; "-" may stand for stdout once.
void check_outputs_distinct(std::span<const NamedPath> inputs, std::span<const NamedPath> outputs);

// A file name from data (a point id, a footprint id): no separators, no "..", no control
// characters, never empty, at most 100 bytes.
std::string safe_file_stem(const std::string& id);

}  // namespace umbra

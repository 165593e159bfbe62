#include "core/output_file.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <system_error>

#include "core/error.hpp"
#include "core/log.hpp"

namespace umbra {
namespace {

// Temporary files the signal handler removes. A slot is written before it is marked active, and
// the handler reads only active slots, so it never sees a half-written path.
constexpr std::size_t kPathBytes = 4096;
struct CleanupSlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 active
  std::array<char, kPathBytes> path{};
  std::array<char, kPathBytes> aux{};  // GDAL's PAM side-car of the temporary file
};
std::array<CleanupSlot, 64> g_cleanup;

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (auto& slot : g_cleanup)
    if (slot.state.load() == 2) {
      unlink(slot.path.data());
      unlink(slot.aux.data());
    }
  signal(sig, SIG_DFL);
  raise(sig);
}

void install_signal_cleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction current {};
      sigaction(sig, nullptr, &current);
      if (current.sa_handler != SIG_DFL) continue;  // ignored (nohup) or handled by someone else
      struct sigaction action {};
      action.sa_handler = remove_temporaries_and_reraise;
      sigemptyset(&action.sa_mask);
      sigaction(sig, &action, nullptr);
    }
  });
}

int claim_cleanup_slot(const std::filesystem::path& temp) {
  const std::string path = temp.string(), aux = path + ".aux.xml";
  if (aux.size() >= kPathBytes) return -1;
  install_signal_cleanup();
  for (std::size_t i = 0; i < g_cleanup.size(); ++i) {
    int expected = 0;
    if (!g_cleanup[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(g_cleanup[i].path.data(), path.c_str(), path.size() + 1);
    std::memcpy(g_cleanup[i].aux.data(), aux.c_str(), aux.size() + 1);
    g_cleanup[i].state.store(2);
    return static_cast<int>(i);
  }
  return -1;  // more than 64 outputs open at once: they still work, without signal cleanup
}

void release_cleanup_slot(int slot) {
  if (slot >= 0) g_cleanup[static_cast<std::size_t>(slot)].state.store(0);
}

bool process_alive(long pid) { return kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM; }

// ".NAME.PID-N.tmpEXT": the temporary-file pattern below. Lists, once per folder and process,
// the ones whose process is gone; never deletes them (they may be someone's evidence).
void warn_about_stale_temporaries(const std::filesystem::path& dir) {
  static std::mutex mutex;
  static std::set<std::string> seen;
  {
    std::lock_guard lock(mutex);
    if (!seen.insert(dir.string()).second) return;
  }
  std::error_code error;
  std::vector<std::string> stale;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    const auto tmp = name.find(".tmp");
    if (name.size() < 8 || name[0] != '.' || tmp == std::string::npos) continue;
    const auto dash = name.rfind('-', tmp);
    const auto dot = dash == std::string::npos ? std::string::npos : name.rfind('.', dash);
    if (dot == std::string::npos || dot + 1 >= dash) continue;
    const std::string pid = name.substr(dot + 1, dash - dot - 1);
    if (pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9) continue;
    if (!process_alive(std::stol(pid))) stale.push_back(name);
    if (stale.size() > 20) break;
  }
  if (stale.empty()) return;
  std::string list;
  for (const auto& name : stale) list += (list.empty() ? "" : ", ") + name;
  log::warn("{}: temporary files of interrupted umbra runs (not removed): {}", dir.string(), list);
}

bool is_special(const std::filesystem::file_status& s) {
  return s.type() == std::filesystem::file_type::fifo ||
         s.type() == std::filesystem::file_type::character ||
         s.type() == std::filesystem::file_type::socket;
}

}  // namespace

OutputFile::OutputFile(std::filesystem::path target, OutputMedium medium)
    : target_(std::move(target)) {
  namespace fs = std::filesystem;
  if (medium == OutputMedium::seekable) check_seekable_output(target_.string(), "output");
  if (target_ == "-") {
    to_stdout_ = direct_ = true;
    return;
  }
  std::error_code error;
  const fs::file_status status = fs::status(target_, error);  // follows links
  if (is_special(status)) {
    temp_ = target_;
    direct_ = true;
    return;
  }
  if (fs::is_directory(status)) fail("{}: is a folder, not an output file", target_.string());
  if (fs::is_symlink(fs::symlink_status(target_, error)) && fs::exists(status))
    target_ = fs::canonical(target_);  // replace what the link points to, keep the link
  fs::path dir = target_.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir))
    fail("{}: output folder '{}' does not exist", target_.string(), dir.string());
  if (access(dir.c_str(), W_OK) != 0)
    fail("{}: the output folder '{}' is not writable", target_.string(), dir.string());
  warn_about_stale_temporaries(dir);
  static std::atomic<int> counter{0};
  // Keep the extension: GDAL drivers and sidecar files go by it.
  temp_ = dir / fmt::format(".{}.{}-{}.tmp{}", target_.stem().string(), getpid(), counter++,
                            target_.extension().string());
  cleanup_slot_ = claim_cleanup_slot(temp_);
}

OutputFile::~OutputFile() {
  if (!direct_ && !committed_) {
    std::error_code ignored;
    std::filesystem::remove(temp_, ignored);
    std::filesystem::remove(temp_.string() + ".aux.xml", ignored);
  }
  release_cleanup_slot(cleanup_slot_);
}

void OutputFile::commit() {
  if (direct_) {
    committed_ = true;
    return;
  }
  std::error_code error;
  std::filesystem::rename(temp_, target_, error);
  if (error)
    fail("{}: could not move the finished output into place: {}", target_.string(),
         error.message());
  std::filesystem::remove(temp_.string() + ".aux.xml", error);
  committed_ = true;
}

void check_seekable_output(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  std::error_code error;
  if (path == "-" || is_special(std::filesystem::status(path, error)))
    fail(
        "{} {}: a GeoTIFF or PNG output needs a regular file (it cannot go to stdout, a FIFO or "
        "a device)",
        flag, path);
}

void write_text_file(const std::filesystem::path& path,
                     const std::function<void(std::ostream&)>& write) {
  OutputFile file(path, OutputMedium::text);
  if (file.is_stdout()) {
    write(std::cout);
    std::cout.flush();
    if (!std::cout) fail("stdout: write failed");
    return;
  }
  std::ofstream out(file.temp_path(), std::ios::binary);
  if (!out) fail("{}: cannot write", path.string());
  write(out);
  out.close();
  if (!out) fail("{}: write failed (disk full?)", path.string());
  file.commit();
}

namespace {

struct FileIdentity {
  bool regular = false;  // an existing regular file: compared by device and inode
  dev_t device = 0;
  ino_t inode = 0;
  bool special = false;  // FIFO, device, socket: never compared
  std::string canonical;
};

FileIdentity identify(const std::string& path) {
  FileIdentity id;
  if (path.empty()) return id;
  if (path == "-") {
    id.canonical.push_back('-');  // (an assignment trips GCC 12's -Wrestrict false positive)
    return id;
  }
  struct stat s {};
  if (stat(path.c_str(), &s) == 0) {
    id.regular = S_ISREG(s.st_mode);
    id.special = S_ISFIFO(s.st_mode) || S_ISCHR(s.st_mode) || S_ISSOCK(s.st_mode);
    id.device = s.st_dev;
    id.inode = s.st_ino;
  }
  std::error_code error;
  const auto canonical = std::filesystem::weakly_canonical(std::filesystem::absolute(path), error);
  id.canonical = error ? path : canonical.string();
  return id;
}

bool same_file(const FileIdentity& a, const FileIdentity& b) {
  if (a.special || b.special) return false;
  if (a.regular && b.regular) return a.device == b.device && a.inode == b.inode;
  return a.canonical == b.canonical;
}

}  // namespace

void check_outputs_distinct(std::span<const NamedPath> inputs, std::span<const NamedPath> outputs) {
  std::vector<FileIdentity> out_ids;
  for (const NamedPath& out : outputs) out_ids.push_back(identify(out.path));
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    if (outputs[i].path.empty()) continue;
    for (const NamedPath& in : inputs) {
      if (in.path.empty() || in.path == "-") continue;
      if (same_file(out_ids[i], identify(in.path)))
        fail("{} {} is the same file as the input {} {}; refusing to overwrite an input",
             outputs[i].flag, outputs[i].path, in.flag, in.path);
    }
    for (std::size_t j = 0; j < i; ++j)
      if (!outputs[j].path.empty() && same_file(out_ids[i], out_ids[j]))
        fail("{} {} and {} {} name the same file; give each output its own name", outputs[j].flag,
             outputs[j].path, outputs[i].flag, outputs[i].path);
  }
}

std::string safe_file_stem(const std::string& id) {
  std::string stem;
  for (unsigned char c : id) {
    if (stem.size() >= 100) break;
    const bool keep = std::isalnum(c) != 0 || c == '-' || c == '_' || c >= 0x80 ||
                      (c == '.' && !stem.empty() && stem.back() != '.');  // no "..", no ".x"
    stem.push_back(keep ? static_cast<char>(c) : '_');
  }
  return stem.empty() ? std::string("_") : stem;
}

}  // namespace umbra

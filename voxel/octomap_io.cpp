#include "voxel/octomap_io.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "core/error.hpp"
#include "core/output_file.hpp"

namespace umbra::voxel {
namespace {

double probability(float log_odds) {
  return 1.0 / (1.0 + std::exp(-static_cast<double>(log_odds)));
}

std::string extension(const std::filesystem::path& path) { return path.extension().string(); }

// Debian's liboctomap is built with its debug output, which it writes to stderr (std::cerr and
// fprintf) while reading ("Reading octree type OcTree", "Done (N nodes)", and its reasons for
// refusing a file): kept out of umbra's own messages, its error added to umbra's when the read
// fails. Only around a read, which runs before any other thread writes.
class StderrCapture {
 public:
  StderrCapture() : file_(std::tmpfile()) {
    if (file_ == nullptr) return;
    std::fflush(stderr);
    saved_fd_ = ::dup(2);
    if (saved_fd_ < 0) return;  // without a copy of stderr, leave it alone
    if (::dup2(::fileno(file_), 2) < 0) {
      ::close(saved_fd_);
      saved_fd_ = -1;
      return;
    }
    saved_buf_ = std::cerr.rdbuf(text_.rdbuf());
  }
  ~StderrCapture() {
    restore();
    if (file_ != nullptr) std::fclose(file_);
  }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;

  // ": liboctomap says ..." (its last error line, else its last line), or nothing.
  std::string said() {
    restore();
    std::string all = text_.str();
    if (file_ != nullptr) {
      std::rewind(file_);
      char buffer[4096];
      std::size_t n;
      while ((n = std::fread(buffer, 1, sizeof buffer, file_)) > 0) all.append(buffer, n);
    }
    std::string last, last_error;
    std::istringstream lines(all);
    for (std::string line; std::getline(lines, line);) {
      while (!line.empty() && (line.back() == ' ' || line.back() == '\r')) line.pop_back();
      if (line.empty()) continue;
      last = line;
      if (line.find("ERROR") != std::string::npos || line.find("Error") != std::string::npos)
        last_error = line;
    }
    const std::string& pick = last_error.empty() ? last : last_error;
    return pick.empty() ? std::string() : ": liboctomap says \"" + pick + "\"";
  }

 private:
  void restore() {
    if (saved_fd_ < 0) return;
    std::cerr.flush();
    std::fflush(stderr);
    ::dup2(saved_fd_, 2);
    ::close(saved_fd_);
    saved_fd_ = -1;
    std::cerr.rdbuf(saved_buf_);
  }

  std::FILE* file_;
  int saved_fd_ = -1;
  std::ostringstream text_;
  std::streambuf* saved_buf_ = nullptr;
};

}  // namespace

bool is_octomap_path(const std::filesystem::path& path) {
  return extension(path) == ".bt" || extension(path) == ".ot";
}

void write_octomap(const VoxelMap& map, const std::filesystem::path& path) {
  if (!map.volume.fits_octomap())
    fail(
        "{}: the map's box has voxels outside OctoMap's key range (32 768 voxels of {:g} m each "
        "side of the origin); move the origin into the area with --origin, or write umbra's own "
        "format",
        path.string(), map.volume.resolution);
  octomap::OcTree tree(map.volume.resolution);
  if (map.rule == UpdateRule::noisy_or) {
    tree.setClampingThresMin(probability(map.clamp_min));
    tree.setClampingThresMax(probability(map.clamp_max));
  }
  map.bricks.for_each([&](const VoxelKey& k, float v) {
    const octomap::OcTreeKey key(static_cast<octomap::key_type>(k.x),
                                 static_cast<octomap::key_type>(k.y),
                                 static_cast<octomap::key_type>(k.z));
    tree.setNodeValue(key, v, /*lazy_eval=*/true);
  });
  tree.updateInnerOccupancy();
  OutputFile out(path);
  {
    std::ofstream stream(out.temp_path(), std::ios::binary);
    // A .bt holds occupied/free only: liboctomap's writeBinary reduces the tree to those classes
    // and prunes it first (what OctoMap's own .bt files are), so umbra's is the same file.
    const bool ok = extension(path) == ".bt" ? tree.writeBinary(stream) : tree.write(stream);
    stream.flush();
    if (!ok || !stream) fail("{}: could not write the OctoMap file", path.string());
  }
  out.commit();
}

void read_octomap(const std::filesystem::path& path, VoxelMap& map) {
  std::unique_ptr<octomap::OcTree> tree;
  if (extension(path) == ".bt") {
    tree = std::make_unique<octomap::OcTree>(map.volume.resolution);
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("{}: cannot open", path.string());
    StderrCapture library;
    if (!tree->readBinary(in))
      fail("{}: not an OctoMap binary tree (.bt) liboctomap reads{}", path.string(),
           library.said());
    // liboctomap stops quietly at the end of a file cut short, with the tree read so far.
    if (in.fail()) fail("{}: the OctoMap file ends inside its tree (truncated?)", path.string());
  } else {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("{}: cannot open", path.string());
    StderrCapture library;
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(in));
    if (!any)
      fail("{}: not an OctoMap tree (.ot) liboctomap reads{}", path.string(), library.said());
    if (in.fail()) fail("{}: the OctoMap file ends inside its tree (truncated?)", path.string());
    auto* occupancy = dynamic_cast<octomap::OcTree*>(any.get());
    if (occupancy == nullptr)
      fail("{}: holds an OctoMap {}, not an OcTree", path.string(), any->getTreeType());
    any.release();
    tree.reset(occupancy);
  }
  if (std::fabs(tree->getResolution() - map.volume.resolution) > 1e-9 * map.volume.resolution)
    fail("{}: its resolution is {:g} m, the map's {:g} m", path.string(), tree->getResolution(),
         map.volume.resolution);
  const unsigned depth = tree->getTreeDepth();
  // Pruned leaves stand for up to 2^48 voxels each: count before expanding.
  double voxels = 0;
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it)
    voxels += std::pow(8.0, static_cast<double>(depth - it.getDepth()));
  if (voxels > 1e9)
    fail(
        "{}: its leaves expand to {:.3g} voxels of {:g} m (more than 10^9); umbra's maps hold "
        "every known voxel",
        path.string(), voxels, map.volume.resolution);
  for (auto it = tree->begin_leafs(), end = tree->end_leafs(); it != end; ++it) {
    const int side = 1 << (depth - it.getDepth());
    const octomap::OcTreeKey k = it.getIndexKey();
    const float v = it->getLogOdds();
    for (int dz = 0; dz < side; ++dz)
      for (int dy = 0; dy < side; ++dy)
        for (int dx = 0; dx < side; ++dx)
          map.bricks.touch({k[0] + dx, k[1] + dy, k[2] + dz}, v) = v;
  }
}

}  // namespace umbra::voxel

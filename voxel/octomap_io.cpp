#include "voxel/octomap_io.hpp"

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <fstream>
#include <memory>

#include "core/error.hpp"
#include "core/output_file.hpp"

namespace umbra::voxel {
namespace {

double probability(float log_odds) {
  return 1.0 / (1.0 + std::exp(-static_cast<double>(log_odds)));
}

std::string extension(const std::filesystem::path& path) { return path.extension().string(); }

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
    const bool ok = extension(path) == ".bt" ? tree.writeBinaryConst(stream) : tree.write(stream);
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
    if (!tree->readBinary(in))
      fail("{}: not an OctoMap binary tree (.bt) liboctomap reads", path.string());
  } else {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail("{}: cannot open", path.string());
    std::unique_ptr<octomap::AbstractOcTree> any(octomap::AbstractOcTree::read(in));
    if (!any) fail("{}: not an OctoMap tree (.ot) liboctomap reads", path.string());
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

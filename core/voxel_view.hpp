#pragma once
// A non-owning 3D view of a dense block of voxels, x fastest, then y, then z: what the voxel
// kernels (ray accumulation into bricks, the CPU and the Vulkan implementation alike) see of a
// brick or a tile, never a hash map or OctoMap type. Like GridView for rasters.
#include <cstdint>

namespace umbra {

struct VoxelIndex {
  std::int64_t x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelIndex&, const VoxelIndex&) = default;
};

template <class T>
struct VoxelView {
  T* data = nullptr;
  std::int64_t size_x = 0, size_y = 0, size_z = 0;
  std::int64_t stride_y = 0;  // elements between (x, y, z) and (x, y + 1, z)
  std::int64_t stride_z = 0;  // elements between (x, y, z) and (x, y, z + 1)

  // A contiguous block of sx * sy * sz elements.
  static VoxelView dense(T* data, std::int64_t sx, std::int64_t sy, std::int64_t sz) {
    return {data, sx, sy, sz, sx, sx * sy};
  }
  T& operator()(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return data[z * stride_z + y * stride_y + x];
  }
  T& operator()(const VoxelIndex& v) const { return (*this)(v.x, v.y, v.z); }
  bool contains(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return x >= 0 && y >= 0 && z >= 0 && x < size_x && y < size_y && z < size_z;
  }
  std::int64_t voxel_count() const { return size_x * size_y * size_z; }
  operator VoxelView<const T>() const { return {data, size_x, size_y, size_z, stride_y, stride_z}; }
};

}  // namespace umbra

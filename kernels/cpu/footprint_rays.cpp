// The CPU footprint crossing kernel (TBB over paths): the reference of the family, the maths of
// kernels/footprint_rays_common.h in the order the shader runs it.
#include "kernels/cpu/footprint_rays.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <optional>
#include <vector>

#include "core/error.hpp"
#include "kernels/cpu/footprint_grid.hpp"

namespace umbra::kernels {
namespace {

// Inserts (footprint, distance, perimeter) into the path's sorted slots; `kept` slots are full.
void keep_nearest(std::uint32_t kept, std::uint32_t footprint, float distance, float perimeter,
                  std::uint32_t* f, float* d, float* p) {
  std::uint32_t k = kept < kFootprintRayCapacity ? kept : kFootprintRayCapacity;
  if (k == kFootprintRayCapacity && !(distance < d[k - 1])) return;
  if (k == kFootprintRayCapacity) --k;
  while (k > 0 && distance < d[k - 1]) {
    f[k] = f[k - 1], d[k] = d[k - 1], p[k] = p[k - 1];
    --k;
  }
  f[k] = footprint, d[k] = distance, p[k] = perimeter;
}

// Crosses one path with footprint i; kept counts the footprints entered so far.
void cross_one(const FootprintEdges& fp, std::size_t i, float px, float py, float sx, float sy,
               float max_t, std::uint32_t& kept, std::uint32_t* f, float* d, float* p) {
  const float* box = fp.boxes.data() + 4 * i;
  if (!umbra_path_meets_box(px, py, sx, sy, max_t, box[0], box[1], box[2], box[3])) return;
  std::uint32_t crossings = 0;
  float nearest = 0.0f, along = 0.0f;
  for (std::uint32_t e = fp.edge_first[i]; e < fp.edge_first[i + 1]; ++e) {
    const float* edge = fp.edges.data() + std::size_t{e} * kFootprintEdgeFloats;
    const UmbraEdgeCrossing c =
        umbra_edge_crossing(px, py, sx, sy, edge[0], edge[1], edge[2], edge[3]);
    if (c.crosses == 0) continue;
    if (crossings == 0 || c.t < nearest) {
      nearest = c.t;
      along = edge[4] + c.s * edge[5];
    }
    ++crossings;
  }
  if (crossings % 2 == 1) {
    keep_nearest(kept++, static_cast<std::uint32_t>(i), 0.0f, kFootprintInside, f, d, p);
  } else if (crossings > 0 && nearest <= max_t) {
    keep_nearest(kept++, static_cast<std::uint32_t>(i), nearest, along, f, d, p);
  }
}

class CpuFootprintRayKernel final : public FootprintRayKernel {
 public:
  void cross(const FootprintEdges& fp, std::span<const float> paths,
             const FootprintCrossings& out) override {
    cpu::cross_footprints(fp, paths, out, fp.footprints() >= cpu::kFootprintGridMin);
  }
};

}  // namespace

void cpu::cross_footprints(const FootprintEdges& fp, std::span<const float> paths,
                           const FootprintCrossings& out, bool use_grid) {
  const std::size_t count = paths.size() / kFootprintPathFloats;
  if (out.count.size() < count || out.footprint.size() < count * kFootprintRayCapacity ||
      out.distance.size() < count * kFootprintRayCapacity ||
      out.perimeter.size() < count * kFootprintRayCapacity)
    fail("internal: footprint crossing outputs smaller than the paths");
  const std::size_t footprints = fp.footprints();
  std::optional<cpu::FootprintGrid> grid;
  if (use_grid) grid.emplace(fp);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, count, 256), [&](const auto& range) {
    std::vector<std::uint32_t> candidates;
    for (std::size_t r = range.begin(); r != range.end(); ++r) {
      const float* path = paths.data() + r * kFootprintPathFloats;
      const float px = path[0], py = path[1], sx = path[2], sy = path[3], max_t = path[4];
      std::uint32_t* f = out.footprint.data() + r * kFootprintRayCapacity;
      float* d = out.distance.data() + r * kFootprintRayCapacity;
      float* p = out.perimeter.data() + r * kFootprintRayCapacity;
      std::uint32_t kept = 0;
      if (grid) {
        // The same tests in the same (footprint) order as below, on the candidates only.
        grid->candidates(px, py, sx, sy, max_t, candidates);
        for (const std::uint32_t i : candidates)
          cross_one(fp, i, px, py, sx, sy, max_t, kept, f, d, p);
      } else {
        for (std::size_t i = 0; i < footprints; ++i)
          cross_one(fp, i, px, py, sx, sy, max_t, kept, f, d, p);
      }
      out.count[r] = kept;
    }
  });
}

std::unique_ptr<FootprintRayKernel> make_cpu_footprint_ray_kernel() {
  return std::make_unique<CpuFootprintRayKernel>();
}

}  // namespace umbra::kernels

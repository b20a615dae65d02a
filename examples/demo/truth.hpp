// disc_demo's ground truth: the voxels each scene instance was observed in, accumulated from the
// depth and instance images of every integrated frame.
//
// A (voxel, instance) observation is one 64-bit code, voxel-major: code = voxel * R + instance,
// with voxel a dense index into the scene's bounding grid and R = instances + 1. Sorting codes
// therefore groups the instances of a voxel together, so the same sorted array answers "which
// instances own this voxel" (a range) and "did instance i see voxel v" (one lookup).
#pragma once

#include <disc/core.hpp>
#include <disc/geometry/camera.hpp>
#include <disc/sim/noise.hpp>
#include <disc/sim/scene_types.hpp>
#include <disc/sim/voxel_codes.hpp>
#include <disc/voxel/voxel_key.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace disc_demo {

/// Dense voxel indices of the scene's grid combined with instance ids (disc::sim's, shared with
/// the coverage analysis).
using disc::sim::voxel_coder;

/// Which measured pixels measure a surface: those within the noise model's
/// surface_deviation_bound of the clean depth (all of them when `clean` is empty). Flying pixels,
/// which the sensor places between two surfaces, measure neither.
struct surface_filter {
  disc::view<const float> clean;
  disc::sim::noise_config noise;
  float fx = 1;

  [[nodiscard]] DISC_HD bool keeps(std::size_t i, float z) const {
    if (clean.empty()) return true;
    const float d = z - clean[i];
    return (d < 0 ? -d : d) <= noise.surface_deviation_bound(clean[i], fx);
  }
};

/// Writes the code of every pixel's (voxel, instance), or invalid where the pixel has no depth
/// in [min_depth, max_depth], no instance, a depth the filter rejects, or a column or row that is
/// not a multiple of `stride` (the mapper's back-projection stride). A named function: nvcc's
/// extended lambdas need one.
template <class P>
void pixel_codes(const P& policy, const voxel_coder& coder, const disc::pinhole_camera& cam,
                 const disc::rigid_transform& pose, disc::view<const float> depth,
                 disc::view<const std::uint32_t> instance, const surface_filter& filter,
                 float min_depth, float max_depth, std::size_t stride,
                 disc::view<std::uint64_t> out) {
  const auto w = static_cast<std::size_t>(cam.width);
  disc::for_each_index(policy, out.size(), [=] DISC_HD(std::size_t i) {
    const float z = depth[i];
    std::uint64_t c = voxel_coder::invalid;
    const bool sampled = (i % w) % stride == 0 && (i / w) % stride == 0;
    if (sampled && instance[i] != 0 && z >= min_depth && z <= max_depth && filter.keeps(i, z)) {
      const disc::vec3f p =
          pose.apply(cam.unproject(static_cast<float>(i % w), static_cast<float>(i / w), z));
      disc::voxel_key k;
      if (disc::voxel_of(p, coder.voxel_size, k) == disc::voxel_status::ok) {
        const std::uint64_t v = coder.index(k);
        if (v != voxel_coder::invalid) c = coder.code(v, instance[i]);
      }
    }
    out[i] = c;
  });
}

/// The observed (voxel, instance) codes of all frames so far, sorted and unique on the host.
/// Each frame's codes are sorted and deduplicated with the policy; the host merges them in
/// geometrically growing batches, so the total work stays O(N log N).
class truth_accumulator {
 public:
  truth_accumulator(voxel_coder coder, float min_depth, float max_depth, int stride = 1)
      : coder_(coder),
        min_depth_(min_depth),
        max_depth_(max_depth),
        stride_(static_cast<std::size_t>(stride)) {}

  template <class P>
  void add_frame(const P& policy, const disc::pinhole_camera& cam, const Eigen::Matrix4f& pose,
                 disc::view<const float> depth, disc::view<const std::uint32_t> instance,
                 const surface_filter& filter = {}) {
    using M = disc::memory_space_t<P>;
    disc::buffer<std::uint64_t, M> codes(policy, cam.pixel_count());
    pixel_codes(policy, coder_, cam, disc::to_rigid_transform(pose, "disc_demo"), depth, instance,
                filter, min_depth_, max_depth_, stride_, codes.view());
    disc::sort(policy, codes);
    const std::size_t n = disc::unique(policy, codes);
    const auto host = disc::to_host(policy, codes.view().first(n));
    for (std::uint64_t c : host)
      if (c != voxel_coder::invalid) pending_.push_back(c);
    if (pending_.size() > std::max<std::size_t>(std::size_t{1} << 21, codes_.size())) flush();
  }

  /// The sorted unique codes (merging what is pending).
  const std::vector<std::uint64_t>& codes() {
    flush();
    return codes_;
  }
  [[nodiscard]] const voxel_coder& coder() const { return coder_; }

 private:
  void flush() {
    if (pending_.empty()) return;
    std::sort(pending_.begin(), pending_.end());
    pending_.erase(std::unique(pending_.begin(), pending_.end()), pending_.end());
    std::vector<std::uint64_t> merged;
    merged.reserve(codes_.size() + pending_.size());
    std::set_union(codes_.begin(), codes_.end(), pending_.begin(), pending_.end(),
                   std::back_inserter(merged));
    codes_ = std::move(merged);
    pending_.clear();
  }

  voxel_coder coder_;
  float min_depth_, max_depth_;
  std::size_t stride_;
  std::vector<std::uint64_t> codes_, pending_;
};

/// Observed voxels per instance id (index = id) from sorted codes.
inline std::vector<std::uint64_t> observed_counts(const voxel_coder& coder,
                                                  const std::vector<std::uint64_t>& codes) {
  std::vector<std::uint64_t> count(coder.radix, 0);
  for (std::uint64_t c : codes)
    ++count[c % coder.radix];
  return count;
}

}  // namespace disc_demo

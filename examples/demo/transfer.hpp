// disc_demo's surface protocol: the prediction resampled onto the true surfaces before instances
// are matched, as ConceptGraphs resamples onto the reconstruction and ScanNet scores instances
// on the ground-truth mesh's vertices. A noisy map's instances are two to four times as thick as
// the surfaces they measure; resampled, each is judged by which surface voxels it claims.
#pragma once

#include "quality.hpp"

#include <disc/eval/association.hpp>

#include <algorithm>
#include <cstdint>
#include <utility>
#include <vector>

namespace disc_demo {

/// The distinct voxels of a set of (voxel, owner) pairs and each one's owners.
struct owned_voxels {
  std::vector<std::uint64_t> voxels;  ///< ascending dense indices
  std::vector<std::size_t> begin;     ///< owners of voxels[i]: owners[begin[i], begin[i + 1])
  std::vector<std::uint32_t> owners;
};

inline owned_voxels owned_by(std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs) {
  std::sort(pairs.begin(), pairs.end());
  owned_voxels o;
  for (const auto& [v, p] : pairs) {
    if (o.voxels.empty() || o.voxels.back() != v) {
      o.voxels.push_back(v);
      o.begin.push_back(o.owners.size());
    }
    o.owners.push_back(p);
  }
  o.begin.push_back(o.owners.size());
  return o;
}

template <class P>
auto centres_of(const P& policy, const voxel_coder& coder, const std::vector<std::uint64_t>& v) {
  std::vector<disc::vec3f> c(v.size());
  for (std::size_t i = 0; i < v.size(); ++i)
    c[i] = coder.centre(v[i]);
  return disc::to_buffer(policy, c);
}

/// The prediction resampled onto the truth: every distinct voxel of `codes` (sorted truth codes)
/// takes the instances of its nearest predicted voxel within `radius` metres (the voxel itself
/// when it is predicted; a voxel may hold several instances). Returns, per entry of pred, the
/// truth voxels it took, ascending.
template <class P>
predicted_instances transfer_to_truth(const P& policy, const predicted_instances& pred,
                                      const voxel_coder& coder,
                                      const std::vector<std::uint64_t>& codes, double radius) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs;
  for (std::uint32_t p = 0; p < pred.ids.size(); ++p)
    for (disc::voxel_key k : pred.voxels[p])
      if (const std::uint64_t v = coder.index(k); v != voxel_coder::invalid)
        pairs.push_back({v, p});
  const owned_voxels owned = owned_by(std::move(pairs));
  std::vector<std::uint64_t> truth;
  for (std::uint64_t c : codes)
    if (truth.empty() || truth.back() != c / coder.radix) truth.push_back(c / coder.radix);
  const auto nb = disc::eval::find_nearest(policy, centres_of(policy, coder, truth),
                                           centres_of(policy, coder, owned.voxels), 1, radius);
  const auto nearest = disc::to_host(policy, nb.indices);
  predicted_instances out{pred.ids, std::vector<std::vector<disc::voxel_key>>(pred.ids.size())};
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const std::uint32_t j = nearest[i];
    if (j == disc::eval::no_neighbour) continue;
    const auto k = coder.coordinates(truth[i]);
    for (std::size_t o = owned.begin[j]; o < owned.begin[j + 1]; ++o)
      out.voxels[owned.owners[o]].push_back(disc::voxel_key::pack(k.x, k.y, k.z));
  }
  return out;
}

}  // namespace disc_demo

// The per-frame decisions: which overlapping node pairs unite (overlap ratio and DINO gate) and
// union-find over all of them at once (detail/plan.hpp turns the components into the frame's
// changes). Components do not depend on the order of segments or pairs.
//
// A segment that passes the association gate with several instances joins its best one (highest
// DINO cosine) and only those others whose own descriptors pass the merge gate against it: a
// mask that covers an object and the wall behind it must not weld the two instances together
// through union-find.
#pragma once

#include <disc/cluster/detail/union_find.hpp>
#include <disc/core.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/core/exact_arithmetic.hpp>
#include <disc/core/fused.hpp>
#include <disc/map/detail/overlap.hpp>

#include <bit>
#include <cmath>
#include <cstdint>

namespace disc::detail {

/// Thresholds of a union: segment-instance pairs (association) and the others (merges).
struct association_rule {
  float assoc_overlap = 0.25f;
  float assoc_dino = 0.5f;
  float merge_overlap = 0.5f;
  float merge_dino = 0.5f;
  /// Merges need the ratio in both directions (shared / larger set), as BBQ's final merge.
  bool both_directions = false;
};

/// Descriptor rows of the nodes: instances from the DINO bank, segments from the frame.
struct node_descriptors {
  view<const std::uint32_t> active;
  view<const float> instance_rows;  ///< bank rows, indexed by instance id
  view<const float> segment_rows;   ///< one row per segment node
  std::uint32_t channels = 0;

  DISC_HD const float* row(std::uint32_t n) const {
    return n < active.size() ? instance_rows.data() + std::size_t{active[n]} * channels
                             : segment_rows.data() + (n - active.size()) * std::size_t{channels};
  }
};

/// Rounded as written, so that both backends take the same gate and best-candidate decisions.
DISC_HD inline float cosine(const float* a, const float* b, std::uint32_t c) {
  float ab = 0, aa = 0, bb = 0;
  for (std::uint32_t i = 0; i < c; ++i) {
    ab = add_rn(ab, mul_rn(a[i], b[i]));
    aa = add_rn(aa, mul_rn(a[i], a[i]));
    bb = add_rn(bb, mul_rn(b[i], b[i]));
  }
  return aa > 0 && bb > 0 ? div_rn(ab, mul_rn(sqrt_rn(aa), sqrt_rn(bb))) : 0.0f;
}

/// A key whose unsigned order is the order of the floats (for atomic max over cosines).
DISC_HD inline std::uint32_t float_order_key(float x) {
  const auto b = std::bit_cast<std::uint32_t>(x);
  return (b & 0x80000000u) ? ~b : (b | 0x80000000u);
}

/// The DINO cosine of overlapping nodes a < b when they unite, NaN when they do not: the larger
/// of the two directional overlap ratios (the smaller with both_directions, for merges) and the
/// cosine against the pair kind's thresholds.
DISC_HD inline float united_cosine(const node_voxels& nv, const node_descriptors& nd,
                                   const association_rule& rule, std::uint32_t a, std::uint32_t b,
                                   std::uint32_t shared) {
  const float sa = static_cast<float>(nv.size(a)), sb = static_cast<float>(nv.size(b));
  const bool assoc = nv.is_instance(a) != nv.is_instance(b);
  const bool strict = rule.both_directions && !assoc;
  const float ratio = static_cast<float>(shared) / ((sa < sb) != strict ? sa : sb);
  if (ratio < (assoc ? rule.assoc_overlap : rule.merge_overlap)) return NAN;
  const float c = cosine(nd.row(a), nd.row(b), nd.channels);
  return c >= (assoc ? rule.assoc_dino : rule.merge_dino) ? c : NAN;
}

/// Overlap pair i: passed[i] = whether it passes its gate, and for a (segment, instance) pair
/// that passes, the atomic maximum of best[segment - a] with the instance's key (best_instances).
struct best_instance_of_segment {
  node_voxels nv;
  node_descriptors nd;
  association_rule rule;
  view<const std::uint64_t> pairs;
  view<const std::uint32_t> shared;
  view<std::uint8_t> passed;
  view<std::uint64_t> best;
  std::uint32_t a;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t x = pair_first(pairs[i]), y = pair_second(pairs[i]);
    const float c = united_cosine(nv, nd, rule, x, y, shared[i]);
    passed[i] = c == c ? 1 : 0;  // not NaN
    if (!passed[i] || nv.is_instance(x) == nv.is_instance(y)) return;
    const std::uint32_t inst = nv.is_instance(x) ? x : y, seg = inst == x ? y : x;
    atomic_fetch_max(best[seg - a], (std::uint64_t{float_order_key(c)} << 32) | ~inst);
  }
};

/// Per segment (node - active count): the best instance among those it passes the association
/// gate with, as (cosine key << 32) | ~node, so that a maximum picks the highest cosine and, among
/// equal ones, the smallest node; 0 where none passed (`best` comes zeroed). `passed[i]`: whether
/// pair i passes its gate.
template <class P, class M = memory_space_t<P>>
void best_instances(const P& policy, const node_voxels& nv, const node_descriptors& nd,
                    const association_rule& rule, const node_overlaps<M>& ov,
                    view<std::uint8_t> passed, view<std::uint64_t> best) {
  const auto a = static_cast<std::uint32_t>(nv.active.size());
  for_each_index(
      policy, ov.size,
      best_instance_of_segment{nv, nd, rule, ov.pairs.view(), ov.shared.view(), passed, best, a});
}

/// Unites the nodes of passed overlap pair i, unless it pairs a segment with an instance other
/// than its best one whose descriptor fails the merge gate against the best; counts unions.
struct unite_passed_pair {
  node_voxels nv;
  node_descriptors nd;
  association_rule rule;
  view<const std::uint64_t> pairs;
  view<std::uint8_t> passed;
  view<const std::uint64_t> best;
  view<std::uint32_t> parent;
  view<std::uint32_t> unions;
  std::uint32_t a;
  DISC_HD void operator()(std::size_t i) const {
    if (!passed[i]) return;
    const std::uint32_t x = pair_first(pairs[i]), y = pair_second(pairs[i]);
    if (nv.is_instance(x) != nv.is_instance(y)) {  // a segment and one of its instances
      const std::uint32_t inst = nv.is_instance(x) ? x : y, seg = inst == x ? y : x;
      const auto b = static_cast<std::uint32_t>(~best[seg - a]);
      if (inst != b && cosine(nd.row(inst), nd.row(b), nd.channels) < rule.merge_dino) return;
    }
    uf_unite(parent, x, y);
    atomic_fetch_add(unions[0], 1u);
  }
};

/// The frame's components: root[n] per node (the smallest node of its component), and how many
/// pairs were united, left on the device (count_plan adds it to the plan's census).
template <memory_space M>
struct node_components {
  buffer<std::uint32_t, M> root;
  buffer<std::uint32_t, M> unions;  ///< one counter
};

template <class P, class M = memory_space_t<P>>
node_components<M> unite_nodes(const P& policy, const node_voxels& nv, const node_descriptors& nd,
                               const association_rule& rule, const node_overlaps<M>& ov) {
  const std::uint32_t n = nv.nodes();
  const auto a = static_cast<std::uint32_t>(nv.active.size());
  buffer<std::uint8_t, M> ok(policy, ov.size);
  buffer<std::uint64_t, M> best(policy, n - a);
  node_components<M> c{buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, 1)};
  for_each_indices(policy, fill_loop(best, std::uint64_t{0}), sequence_loop(c.root, 0u),
                   fill_loop(c.unions, 0u));
  best_instances(policy, nv, nd, rule, ov, ok.view(), best.view());
  auto pv = c.root.view();
  for_each_index(policy, ov.size,
                 unite_passed_pair{nv, nd, rule, ov.pairs.view(), ok.view(), best.view(), pv,
                                   c.unions.view(), a});
  uf_flatten(policy, pv);
  return c;
}

}  // namespace disc::detail

// The per-frame decisions: which overlapping node pairs unite (overlap ratio and DINO gate),
// union-find over all of them at once, and the survivor of every changed node. Components do not
// depend on the order of segments or pairs; a component's survivor is its smallest instance id,
// or a new id when it holds only segments.
//
// A segment that passes the association gate with several instances joins its best one (highest
// DINO cosine) and only those others whose own descriptors pass the merge gate against it: a
// mask that covers an object and the wall behind it must not weld the two instances together
// through union-find.
#pragma once

#include <disc/cluster/detail/union_find.hpp>
#include <disc/core.hpp>
#include <disc/core/exact_arithmetic.hpp>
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

/// Per segment (node - active count): the best instance among those it passes the association
/// gate with, as (cosine key << 32) | ~node, so that a maximum picks the highest cosine and, among
/// equal ones, the smallest node; 0 where none passed. `passed[i]`: whether pair i passes its gate.
template <class P, class M = memory_space_t<P>>
buffer<std::uint64_t, M> best_instances(const P& policy, const node_voxels& nv,
                                        const node_descriptors& nd, const association_rule& rule,
                                        const node_overlaps<M>& ov,
                                        buffer<std::uint8_t, M>& passed) {
  const auto a = static_cast<std::uint32_t>(nv.active.size());
  buffer<std::uint64_t, M> best(policy, nv.nodes() - a);
  fill(policy, best, std::uint64_t{0});
  passed = buffer<std::uint8_t, M>(policy, ov.size);
  auto bv = best.view();
  auto ok = passed.view();
  auto pairs = ov.pairs.view();
  auto shared = ov.shared.view();
  for_each_index(policy, ov.size, [=] DISC_HD(std::size_t i) {
    const std::uint32_t x = pair_first(pairs[i]), y = pair_second(pairs[i]);
    const float c = united_cosine(nv, nd, rule, x, y, shared[i]);
    ok[i] = c == c ? 1 : 0;  // not NaN
    if (!ok[i] || nv.is_instance(x) == nv.is_instance(y)) return;
    const std::uint32_t inst = nv.is_instance(x) ? x : y, seg = inst == x ? y : x;
    atomic_fetch_max(bv[seg - a], (std::uint64_t{float_order_key(c)} << 32) | ~inst);
  });
  return best;
}

/// The frame's components: root[n] per node (the smallest node of its component).
template <class P, class M = memory_space_t<P>>
buffer<std::uint32_t, M> unite_nodes(const P& policy, const node_voxels& nv,
                                     const node_descriptors& nd, const association_rule& rule,
                                     const node_overlaps<M>& ov, std::size_t& unions) {
  const std::uint32_t n = nv.nodes();
  const auto a = static_cast<std::uint32_t>(nv.active.size());
  buffer<std::uint8_t, M> ok;
  const auto best = best_instances(policy, nv, nd, rule, ov, ok);
  buffer<std::uint32_t, M> parent(policy, n);
  sequence(policy, parent, 0u);
  buffer<std::uint32_t, M> passed(policy, 1);
  fill(policy, passed, 0u);
  auto pv = parent.view();
  auto pairs = ov.pairs.view();
  auto okv = ok.view();
  auto bv = best.view();
  auto cnt = passed.view();
  for_each_index(policy, ov.size, [=] DISC_HD(std::size_t i) {
    if (!okv[i]) return;
    const std::uint32_t x = pair_first(pairs[i]), y = pair_second(pairs[i]);
    if (nv.is_instance(x) != nv.is_instance(y)) {  // a segment and one of its instances
      const std::uint32_t inst = nv.is_instance(x) ? x : y, seg = inst == x ? y : x;
      const auto b = static_cast<std::uint32_t>(~bv[seg - a]);
      if (inst != b && cosine(nd.row(inst), nd.row(b), nd.channels) < rule.merge_dino) return;
    }
    uf_unite(pv, x, y);
    atomic_fetch_add(cnt[0], 1u);
  });
  uf_flatten(policy, pv);
  unions = to_host(policy, passed)[0];
  return parent;
}

/// What a frame changes: every node whose component holds a segment or several instances, with
/// the id it ends up as.
template <memory_space M>
struct frame_plan {
  buffer<std::uint32_t, M> nodes;      ///< changed nodes, ascending
  buffer<std::uint32_t, M> survivor;   ///< per changed node: its component's id
  buffer<std::uint32_t, M> new_roots;  ///< segment nodes that found a new instance, ascending
  std::size_t new_instances = 0;
};

/// The survivors of the changed nodes; new instances get ids first_new, first_new + 1, ... in
/// the order of their smallest segment node.
template <class P, class M = memory_space_t<P>>
frame_plan<M> plan_frame(const P& policy, const node_voxels& nv, view<const std::uint32_t> root,
                         std::uint32_t first_new) {
  const std::uint32_t n = nv.nodes();
  const std::uint32_t a = static_cast<std::uint32_t>(nv.active.size());
  buffer<std::uint32_t, M> comp_size(policy, n);
  fill(policy, comp_size, 0u);
  auto cs = comp_size.view();
  for_each_index(policy, n, [=] DISC_HD(std::size_t i) { atomic_fetch_add(cs[root[i]], 1u); });
  frame_plan<M> plan;
  plan.nodes = buffer<std::uint32_t, M>(policy, n);
  const std::size_t changed = select_indices(
      policy, n, plan.nodes, [=] DISC_HD(std::uint32_t i) { return i >= a || cs[root[i]] >= 2; });
  plan.nodes.resize(policy, changed);
  plan.new_roots = buffer<std::uint32_t, M>(policy, n);
  plan.new_instances = select_indices(
      policy, n, plan.new_roots, [=] DISC_HD(std::uint32_t i) { return i >= a && root[i] == i; });
  plan.new_roots.resize(policy, plan.new_instances);
  buffer<std::uint32_t, M> new_id(policy, n);
  auto ni = new_id.view();
  auto nr = plan.new_roots.view();
  for_each_index(policy, plan.new_instances, [=] DISC_HD(std::size_t p) {
    ni[nr[p]] = first_new + static_cast<std::uint32_t>(p);
  });
  plan.survivor = buffer<std::uint32_t, M>(policy, changed);
  auto sv = plan.survivor.view();
  auto cn = plan.nodes.view();
  const auto active = nv.active;
  for_each_index(policy, changed, [=] DISC_HD(std::size_t j) {
    const std::uint32_t r = root[cn[j]];
    sv[j] = r < a ? active[r] : ni[r];
  });
  return plan;
}

}  // namespace disc::detail

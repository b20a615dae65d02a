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
/// pairs were united, left on the device (plan_frame reads it with its own counts).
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

/// What a frame changes: every node whose component holds a segment or several instances, with
/// the id it ends up as.
template <memory_space M>
struct frame_plan {
  buffer<std::uint32_t, M> nodes;      ///< changed nodes, ascending
  buffer<std::uint32_t, M> survivor;   ///< per changed node: its component's id
  buffer<std::uint32_t, M> new_roots;  ///< segment nodes that found a new instance, ascending
  buffer<std::uint32_t, M> merged_at;  ///< positions in nodes of instances merged into another
  std::size_t new_instances = 0;
  std::size_t associated = 0;  ///< segments that joined an instance of the map
  std::size_t unions = 0;      ///< the components' union count (node_components::unions)
  std::uint32_t id_end = 0;    ///< every id the plan names is below it (the map's size after)

  /// Radix bits that hold every id of the plan.
  [[nodiscard]] int id_bits() const { return key_bits_for(id_end > 0 ? id_end - 1 : 0); }
};

/// Counts node i in the size of its component (comp_size[root[i]]).
struct count_component_node {
  view<std::uint32_t> comp_size;
  view<const std::uint32_t> root;
  DISC_HD void operator()(std::size_t i) const { atomic_fetch_add(comp_size[root[i]], 1u); }
};

/// Whether node i changes: a segment (i >= a), or an instance in a component of several nodes.
struct is_changed_node {
  std::uint32_t a;
  view<std::uint32_t> comp_size;
  view<const std::uint32_t> root;
  DISC_HD bool operator()(std::uint32_t i) const { return i >= a || comp_size[root[i]] >= 2; }
};

/// Whether node i is a segment that is its component's root (founds a new instance).
struct is_new_root {
  std::uint32_t a;
  view<const std::uint32_t> root;
  DISC_HD bool operator()(std::uint32_t i) const { return i >= a && root[i] == i; }
};

/// The sizes of a plan, read back in one value.
struct plan_census {
  std::size_t changed = 0, new_roots = 0, merged = 0, associated = 0, unions = 0;
  DISC_HD friend plan_census operator+(plan_census x, plan_census y) {
    return {x.changed + y.changed, x.new_roots + y.new_roots, x.merged + y.merged,
            x.associated + y.associated, x.unions + y.unions};
  }
};

/// Node i's share of the census. Roots are the smallest nodes, so a component with an instance
/// has an instance root, whose id survives: an instance merges into another exactly when it is
/// not its root, and a segment joins an existing instance exactly when its root is an instance.
/// Node 0 carries the union counter.
struct plan_census_of {
  is_changed_node changed;
  view<const std::uint32_t> unions;
  DISC_HD plan_census operator()(std::size_t i) const {
    const auto n = static_cast<std::uint32_t>(i);
    const std::uint32_t a = changed.a, r = changed.root[n];
    return {changed(n) ? 1u : 0u, n >= a && r == n ? 1u : 0u, n < a && r != n ? 1u : 0u,
            n >= a && r < a ? 1u : 0u, i == 0 ? std::size_t{unions[0]} : 0};
  }
};

/// new_id[new_roots[p]] = first_new + p.
struct assign_new_id {
  view<std::uint32_t> new_id;
  view<std::uint32_t> new_roots;
  std::uint32_t first_new;
  DISC_HD void operator()(std::size_t p) const {
    new_id[new_roots[p]] = first_new + static_cast<std::uint32_t>(p);
  }
};

/// survivor[j] = the id of changed node nodes[j]'s component: its root instance's id, or the new
/// id of its root segment.
struct survivor_of_node {
  view<std::uint32_t> survivor;
  view<std::uint32_t> nodes;
  view<const std::uint32_t> root;
  std::uint32_t a;
  view<const std::uint32_t> active;
  view<std::uint32_t> new_id;
  DISC_HD void operator()(std::size_t j) const {
    const std::uint32_t r = root[nodes[j]];
    survivor[j] = r < a ? active[r] : new_id[r];
  }
};

/// Whether changed node nodes[j] is an instance (below a) merged into another survivor.
struct is_merged_node {
  std::uint32_t a;
  view<const std::uint32_t> nodes;
  view<const std::uint32_t> survivor;
  view<const std::uint32_t> active;
  DISC_HD bool operator()(std::uint32_t j) const {
    return nodes[j] < a && active[nodes[j]] != survivor[j];
  }
};

/// The survivors of the changed nodes; new instances get ids first_new, first_new + 1, ... in
/// the order of their smallest segment node. One read back: the census of the plan's sizes.
template <class P, class M = memory_space_t<P>>
frame_plan<M> plan_frame(const P& policy, const node_voxels& nv, const node_components<M>& comps,
                         std::uint32_t first_new) {
  const std::uint32_t n = nv.nodes();
  const std::uint32_t a = static_cast<std::uint32_t>(nv.active.size());
  const view<const std::uint32_t> root = comps.root.view();
  buffer<std::uint32_t, M> comp_size(policy, n);
  fill(policy, comp_size, 0u);
  auto cs = comp_size.view();
  for_each_index(policy, n, count_component_node{cs, root});
  const is_changed_node changed{a, cs, root};
  const plan_census c =
      transform_reduce(policy, n, plan_census_of{changed, comps.unions.view()}, plan_census{});
  frame_plan<M> plan;
  plan.unions = c.unions;
  plan.associated = c.associated;
  plan.new_instances = c.new_roots;
  plan.id_end = first_new + static_cast<std::uint32_t>(plan.new_instances);
  plan.nodes = buffer<std::uint32_t, M>(policy, c.changed);
  plan.new_roots = buffer<std::uint32_t, M>(policy, c.new_roots);
  detail::select_indices_known(policy, n, plan.nodes, changed);
  detail::select_indices_known(policy, n, plan.new_roots, is_new_root{a, root});
  buffer<std::uint32_t, M> new_id(policy, n);
  auto ni = new_id.view();
  for_each_index(policy, plan.new_instances, assign_new_id{ni, plan.new_roots.view(), first_new});
  plan.survivor = buffer<std::uint32_t, M>(policy, c.changed);
  for_each_index(policy, c.changed,
                 survivor_of_node{plan.survivor.view(), plan.nodes.view(), root, a, nv.active, ni});
  plan.merged_at = buffer<std::uint32_t, M>(policy, c.merged);
  detail::select_indices_known(
      policy, c.changed, plan.merged_at,
      is_merged_node{a, plan.nodes.view(), plan.survivor.view(), nv.active});
  return plan;
}

}  // namespace disc::detail

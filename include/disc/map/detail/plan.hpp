// What a frame changes, from its components (unite_nodes): every node whose component holds a
// segment or several instances, and the id it ends up as: the component's smallest instance id,
// or a new id when it holds only segments. All sizes the later stages allocate by come back in
// one read (plan_census).
#pragma once

#include <disc/core.hpp>
#include <disc/core/detail/sort_bits.hpp>
#include <disc/map/detail/associate.hpp>

#include <cstdint>

namespace disc::detail {

template <memory_space M>
struct frame_plan {
  buffer<std::uint32_t, M> nodes;      ///< changed nodes, ascending
  buffer<std::uint32_t, M> survivor;   ///< per changed node: its component's id
  buffer<std::uint32_t, M> survivors;  ///< the components' ids, unique and ascending
  buffer<std::uint32_t, M> new_roots;  ///< segment nodes that found a new instance, ascending
  buffer<std::uint32_t, M> merged_at;  ///< positions in nodes of instances merged into another
  std::size_t new_instances = 0;
  std::size_t associated = 0;      ///< segments that joined an instance of the map
  std::size_t unions = 0;          ///< the components' union count (node_components::unions)
  std::size_t base_voxels = 0;     ///< the voxels of the survivors that exist (their bases)
  std::size_t brought_voxels = 0;  ///< the voxels of the changed nodes that are no base
  std::size_t old_voxels = 0;      ///< the voxels of the changed instances (all leave the heap)
  std::size_t fused_targets = 0;   ///< survivors that segments other than their root join
  std::size_t merged_targets = 0;  ///< survivors that other instances merge into
  aabb<float> brought_box = aabb<float>::empty();  ///< holds the brought voxels' cubes
  std::uint32_t id_end = 0;  ///< every id the plan names is below it (the map's size after)

  /// Radix bits that hold every id of the plan.
  [[nodiscard]] int id_bits() const { return key_bits_for(id_end > 0 ? id_end - 1 : 0); }
};

/// Counts node i in its component's size (comp_size[root[i]]), and, when it is not the root,
/// in the component's joining segments or merging instances (joins[2 root] or joins[2 root + 1]).
struct count_component_node {
  std::uint32_t a;
  view<std::uint32_t> comp_size;
  view<std::uint32_t> joins;
  view<const std::uint32_t> root;
  DISC_HD void operator()(std::size_t i) const {
    const std::uint32_t r = root[i];
    atomic_fetch_add(comp_size[r], 1u);
    if (r != i) atomic_fetch_add(joins[2 * std::size_t{r} + (i < a ? 1 : 0)], 1u);
  }
};

/// Whether node i changes: a segment (i >= a), or an instance in a component of several nodes.
struct is_changed_node {
  std::uint32_t a;
  view<const std::uint32_t> comp_size;
  view<const std::uint32_t> root;
  DISC_HD bool operator()(std::uint32_t i) const { return i >= a || comp_size[root[i]] >= 2; }
};

/// Whether node i is a changed component's root (one per survivor, in the survivors' order).
struct is_changed_root {
  is_changed_node changed;
  DISC_HD bool operator()(std::uint32_t i) const { return changed.root[i] == i && changed(i); }
};

/// Whether node i is a segment that is its component's root (founds a new instance).
struct is_new_root {
  std::uint32_t a;
  view<const std::uint32_t> root;
  DISC_HD bool operator()(std::uint32_t i) const { return i >= a && root[i] == i; }
};

/// The sizes of a plan, read back in one value.
struct plan_census {
  std::size_t changed = 0, survivors = 0, new_roots = 0, merged = 0, associated = 0, unions = 0,
              base_voxels = 0, brought_voxels = 0, old_voxels = 0, fused_targets = 0,
              merged_targets = 0;
  aabb<float> brought_box = aabb<float>::empty();
  DISC_HD friend plan_census operator+(plan_census x, plan_census y) {
    return {x.changed + y.changed,
            x.survivors + y.survivors,
            x.new_roots + y.new_roots,
            x.merged + y.merged,
            x.associated + y.associated,
            x.unions + y.unions,
            x.base_voxels + y.base_voxels,
            x.brought_voxels + y.brought_voxels,
            x.old_voxels + y.old_voxels,
            x.fused_targets + y.fused_targets,
            x.merged_targets + y.merged_targets,
            merge(x.brought_box, y.brought_box)};
  }
};

/// Node i's share of the census. Roots are the smallest nodes, so a component with an instance
/// has an instance root, whose id survives: an instance merges into another exactly when it is
/// not its root, a segment joins an existing instance exactly when its root is an instance, and
/// a survivor has a base exactly when its root is an instance. A root counts its component once
/// among the survivors that segments join and that instances merge into (the feature banks'
/// target groups). Node 0 carries the union counter (a frame without nodes has no pairs to
/// unite).
struct plan_census_of {
  node_voxels nv;
  is_changed_node changed;
  view<const std::uint32_t> joins;
  view<const std::uint32_t> unions;
  DISC_HD plan_census operator()(std::size_t i) const {
    const auto n = static_cast<std::uint32_t>(i);
    const std::uint32_t a = changed.a, r = changed.root[n];
    const bool c = changed(n), instance = n < a, base = c && instance && r == n;
    plan_census out;
    out.changed = c ? 1 : 0;
    out.survivors = c && r == n ? 1 : 0;
    out.new_roots = !instance && r == n ? 1 : 0;
    out.merged = instance && r != n ? 1 : 0;
    out.associated = !instance && r < a ? 1 : 0;
    out.unions = i == 0 ? unions[0] : 0;
    out.base_voxels = base ? nv.size(n) : 0;
    out.brought_voxels = c && !base ? nv.size(n) : 0;
    if (c && !base) out.brought_box = nv.box(n);
    out.old_voxels = c && instance ? nv.size(n) : 0;
    out.fused_targets = r == n && joins[2 * i] > 0 ? 1 : 0;
    out.merged_targets = r == n && joins[2 * i + 1] > 0 ? 1 : 0;
    return out;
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

/// The id of root node r: its instance's, or the new id of a segment root.
struct root_id {
  std::uint32_t a;
  view<const std::uint32_t> active;
  view<std::uint32_t> new_id;
  DISC_HD std::uint32_t operator()(std::uint32_t r) const { return r < a ? active[r] : new_id[r]; }
};

/// survivor[j] = the id of changed node nodes[j]'s component.
struct survivor_of_node {
  view<std::uint32_t> survivor;
  view<std::uint32_t> nodes;
  view<const std::uint32_t> root;
  root_id id;
  DISC_HD void operator()(std::size_t j) const { survivor[j] = id(root[nodes[j]]); }
};

/// survivors[p] = the id of changed root node survivors[p], in place. Instance roots precede
/// segment roots and map to ascending ids (`active` is sorted), new ids ascend from first_new
/// above them: the survivors come out sorted.
struct root_to_id {
  view<std::uint32_t> survivors;
  root_id id;
  DISC_HD void operator()(std::size_t p) const { survivors[p] = id(survivors[p]); }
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

/// The plan's sizes, counted on the device and not yet read (count_plan).
template <memory_space M>
struct plan_count {
  buffer<std::uint32_t, M> comp_size;  ///< per node: its component's size, by root
  buffer<std::uint32_t, M> joins;      ///< per node: its component's joining segments, merges
  buffer<plan_census, M> census;       ///< one value
};

template <class P, class M = memory_space_t<P>>
plan_count<M> count_plan(const P& policy, const node_voxels& nv, const node_components<M>& comps) {
  const std::uint32_t n = nv.nodes();
  const std::uint32_t a = static_cast<std::uint32_t>(nv.active.size());
  plan_count<M> out{buffer<std::uint32_t, M>(policy, n), buffer<std::uint32_t, M>(policy, 2 * n),
                    buffer<plan_census, M>(policy, 1)};
  const view<const std::uint32_t> root = comps.root.view();
  auto cs = out.comp_size.view();
  auto joins = out.joins.view();
  for_each_indices(policy, fill_loop(cs, 0u), fill_loop(joins, 0u));
  for_each_index(policy, n, count_component_node{a, cs, joins, root});
  transform_reduce_into(
      policy, n, plan_census_of{nv, is_changed_node{a, cs, root}, joins, comps.unions.view()},
      plan_census{}, plus{}, out.census.view());
  return out;
}

/// The frame's plan from its count and the census read from it; new instances get ids
/// first_new, first_new + 1, ... in the order of their smallest segment node. Reads nothing back.
template <class P, class M = memory_space_t<P>>
frame_plan<M> plan_frame(const P& policy, const node_voxels& nv, const node_components<M>& comps,
                         const plan_count<M>& count, const plan_census& c,
                         std::uint32_t first_new) {
  const std::uint32_t n = nv.nodes();
  const std::uint32_t a = static_cast<std::uint32_t>(nv.active.size());
  const view<const std::uint32_t> root = comps.root.view();
  const is_changed_node changed{a, count.comp_size.view(), root};
  frame_plan<M> plan;
  plan.new_instances = c.new_roots;
  plan.associated = c.associated;
  plan.unions = c.unions;
  plan.base_voxels = c.base_voxels;
  plan.brought_voxels = c.brought_voxels;
  plan.old_voxels = c.old_voxels;
  plan.fused_targets = c.fused_targets;
  plan.merged_targets = c.merged_targets;
  plan.brought_box = c.brought_box;
  plan.id_end = first_new + static_cast<std::uint32_t>(plan.new_instances);
  plan.nodes = buffer<std::uint32_t, M>(policy, c.changed);
  plan.survivors = buffer<std::uint32_t, M>(policy, c.survivors);
  plan.new_roots = buffer<std::uint32_t, M>(policy, c.new_roots);
  detail::select_indices_known(policy, n, plan.nodes, changed);
  detail::select_indices_known(policy, n, plan.survivors, is_changed_root{changed});
  detail::select_indices_known(policy, n, plan.new_roots, is_new_root{a, root});
  buffer<std::uint32_t, M> new_id(policy, n);
  const root_id id{a, nv.active, new_id.view()};
  for_each_index(policy, plan.new_instances,
                 assign_new_id{new_id.view(), plan.new_roots.view(), first_new});
  plan.survivor = buffer<std::uint32_t, M>(policy, c.changed);
  for_each_indices(
      policy,
      index_loop{c.changed, survivor_of_node{plan.survivor.view(), plan.nodes.view(), root, id}},
      index_loop{c.survivors, root_to_id{plan.survivors.view(), id}});
  plan.merged_at = buffer<std::uint32_t, M>(policy, c.merged);
  detail::select_indices_known(
      policy, c.changed, plan.merged_at,
      is_merged_node{a, plan.nodes.view(), plan.survivor.view(), nv.active});
  return plan;
}

/// count_plan, one read of its census, then the plan.
template <class P, class M = memory_space_t<P>>
frame_plan<M> plan_frame(const P& policy, const node_voxels& nv, const node_components<M>& comps,
                         std::uint32_t first_new) {
  const plan_count<M> count = count_plan(policy, nv, comps);
  const auto [c] = read_each(policy, count.census.view());
  return plan_frame(policy, nv, comps, count, c, first_new);
}

}  // namespace disc::detail

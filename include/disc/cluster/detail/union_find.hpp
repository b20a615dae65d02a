// Lock-free union-find over a parent array, for kernels and host parallel loops alike.
//
// Invariant: parent[x] <= x, and a root r has parent[r] == r. Unions link the larger root under
// the smaller with a CAS, so every component's root is its smallest element and parents only
// ever decrease. Finds halve paths with plain atomic stores: they only write an ancestor into a
// node that is already not a root, which can never undo a link. Relaxed ordering suffices since
// every write moves a parent to one of its ancestors (the scheme of ECL-CC and of Jayanti and
// Tarjan's randomised-free variant). A halving find racing with a flattening pass could store a
// stale grandparent over a node just set to its root, so final roots come from uf_flatten, a pass
// of its own after the unions whose every store is a root.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/atomic.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/view.hpp>

#include <cstdint>

namespace disc::detail {

/// The current root of `x`, halving the path on the way.
DISC_HD inline std::uint32_t uf_find(view<std::uint32_t> parent, std::uint32_t x) {
  std::uint32_t p = atomic_load(parent[x]);
  while (p != x) {
    const std::uint32_t gp = atomic_load(parent[p]);
    if (gp != p) atomic_store(parent[x], gp);  // x is not a root: gp is an ancestor of x
    x = p;
    p = gp;
  }
  return x;
}

/// Merges the sets of `a` and `b`: the larger root is linked under the smaller.
DISC_HD inline void uf_unite(view<std::uint32_t> parent, std::uint32_t a, std::uint32_t b) {
  while (true) {
    a = uf_find(parent, a);
    b = uf_find(parent, b);
    if (a == b) return;
    if (a < b) {
      const std::uint32_t t = a;
      a = b;
      b = t;
    }
    if (atomic_cas(parent[a], a, b) == a) return;  // a was still a root: linked
  }
}

/// Points parent[i] at its root. Other threads read and write meanwhile: every store is a root
/// and a root is an ancestor of every node whose chain reaches the stored node, so a find that
/// reads a stored value still ends at the same root (the accesses are atomic).
struct flatten_to_root {
  view<std::uint32_t> parent;
  DISC_HD void operator()(std::size_t i) const {
    auto x = static_cast<std::uint32_t>(i);
    std::uint32_t p = atomic_load(parent[x]);
    while (p != x) {
      x = p;
      p = atomic_load(parent[x]);
    }
    atomic_store(parent[i], x);
  }
};

/// parent[i] = the root of i for every i, once all unions are done: one pass in place.
template <class P>
void uf_flatten(const P& policy, view<std::uint32_t> parent) {
  for_each_index(policy, parent.size(), flatten_to_root{parent});
}

}  // namespace disc::detail

// Atomic operations on ordinary memory, one spelling for kernels and host parallel loops.
//
// disc::atomic_ref<T> is libcu++'s cuda::atomic_ref at device scope (it works in host code under
// g++ too) or, where libcu++ is absent (a Debian Thrust without a CUDA toolkit), std::atomic_ref.
// The free functions add what C++20's atomic_ref lacks (min, max) and keep call sites short.
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/functional.hpp>

#if defined(__CUDACC__)
#include <cooperative_groups.h>
#include <cooperative_groups/reduce.h>
#endif

#if __has_include(<cuda/atomic>)
#include <cuda/atomic>
#define DISC_HAS_LIBCUDACXX 1
#else
#include <atomic>
#define DISC_HAS_LIBCUDACXX 0
#endif

namespace disc {

#if DISC_HAS_LIBCUDACXX
template <class T>
using atomic_ref = ::cuda::atomic_ref<T, ::cuda::thread_scope_device>;
using memory_order = ::cuda::std::memory_order;
inline constexpr memory_order memory_order_relaxed = ::cuda::std::memory_order_relaxed;
inline constexpr memory_order memory_order_acquire = ::cuda::std::memory_order_acquire;
inline constexpr memory_order memory_order_release = ::cuda::std::memory_order_release;
inline constexpr memory_order memory_order_acq_rel = ::cuda::std::memory_order_acq_rel;
inline constexpr memory_order memory_order_seq_cst = ::cuda::std::memory_order_seq_cst;
/// A fence for the whole device (or all host threads).
DISC_HD inline void atomic_thread_fence(memory_order order) {
  ::cuda::atomic_thread_fence(order, ::cuda::thread_scope_device);
}
#else
template <class T>
using atomic_ref = std::atomic_ref<T>;
using memory_order = std::memory_order;
inline constexpr memory_order memory_order_relaxed = std::memory_order_relaxed;
inline constexpr memory_order memory_order_acquire = std::memory_order_acquire;
inline constexpr memory_order memory_order_release = std::memory_order_release;
inline constexpr memory_order memory_order_acq_rel = std::memory_order_acq_rel;
inline constexpr memory_order memory_order_seq_cst = std::memory_order_seq_cst;
inline void atomic_thread_fence(memory_order order) {
  std::atomic_thread_fence(order);
}
#endif

/// Atomically `obj += v`; returns the previous value.
template <class T>
DISC_HD T atomic_fetch_add(T& obj, T v, memory_order order = memory_order_relaxed) {
  return atomic_ref<T>(obj).fetch_add(v, order);
}

/// Atomically `obj = (expected == obj) ? desired : obj`; returns the previous value (equal to
/// `expected` exactly when the swap happened).
template <class T>
DISC_HD T atomic_cas(T& obj, T expected, T desired, memory_order order = memory_order_relaxed) {
  atomic_ref<T>(obj).compare_exchange_strong(expected, desired, order);
  return expected;
}

/// Atomically `obj = min(obj, v)`; returns the previous value.
template <class T>
DISC_HD T atomic_fetch_min(T& obj, T v, memory_order order = memory_order_relaxed) {
  atomic_ref<T> ref(obj);
  T old = ref.load(memory_order_relaxed);
  while (v < old && !ref.compare_exchange_weak(old, v, order)) {
  }
  return old;
}

/// Atomically `obj = max(obj, v)`; returns the previous value.
template <class T>
DISC_HD T atomic_fetch_max(T& obj, T v, memory_order order = memory_order_relaxed) {
  atomic_ref<T> ref(obj);
  T old = ref.load(memory_order_relaxed);
  while (old < v && !ref.compare_exchange_weak(old, v, order)) {
  }
  return old;
}

namespace detail {

/// update(obj, v) once for all the lanes of a warp that reach it together with the same obj,
/// their values first combined (associative and commutative `combine`); each host call is
/// alone. A counter that most of a warp hits then takes one atomic instead of 32, where 32
/// serialised ones on one address cost more than the frame's other work in that kernel
/// (docs/benchmarks.md, session 22).
template <class T, class Combine, class Update>
DISC_HD void update_combined(T& obj, T v, Combine combine, Update update) {
#if defined(__CUDA_ARCH__) && __CUDA_ARCH__ >= 700
  namespace cg = cooperative_groups;
  const auto lanes =
      cg::labeled_partition(cg::coalesced_threads(), reinterpret_cast<unsigned long long>(&obj));
  v = cg::reduce(lanes, v, combine);
  if (lanes.thread_rank() != 0) return;
#else
  static_cast<void>(combine);
#endif
  update(obj, v);
}

struct fetch_add_update {
  template <class T>
  DISC_HD void operator()(T& obj, T v) const {
    atomic_fetch_add(obj, v);
  }
};
struct fetch_min_update {
  template <class T>
  DISC_HD void operator()(T& obj, T v) const {
    atomic_fetch_min(obj, v);
  }
};
struct fetch_max_update {
  template <class T>
  DISC_HD void operator()(T& obj, T v) const {
    atomic_fetch_max(obj, v);
  }
};

}  // namespace detail

/// Atomically `obj += v`, `obj = min(obj, v)` and `obj = max(obj, v)` without the previous
/// value: on the device the lanes of a warp that update one obj together combine first and
/// one of them updates it (detail::update_combined). For counters and bounds that many threads
/// hit at once.
template <class T>
DISC_HD void atomic_add_combined(T& obj, T v) {
  detail::update_combined(obj, v, plus{}, detail::fetch_add_update{});
}
template <class T>
DISC_HD void atomic_min_combined(T& obj, T v) {
  detail::update_combined(obj, v, minimum{}, detail::fetch_min_update{});
}
template <class T>
DISC_HD void atomic_max_combined(T& obj, T v) {
  detail::update_combined(obj, v, maximum{}, detail::fetch_max_update{});
}

/// Atomic load and store.
template <class T>
DISC_HD T atomic_load(T& obj, memory_order order = memory_order_relaxed) {
  return atomic_ref<T>(obj).load(order);
}
template <class T>
DISC_HD void atomic_store(T& obj, T v, memory_order order = memory_order_relaxed) {
  atomic_ref<T>(obj).store(v, order);
}

}  // namespace disc

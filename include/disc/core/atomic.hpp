// Atomic operations on ordinary memory, one spelling for kernels and host parallel loops.
//
// disc::atomic_ref<T> is libcu++'s cuda::atomic_ref at device scope (it works in host code under
// g++ too) or, where libcu++ is absent (a Debian Thrust without a CUDA toolkit), std::atomic_ref.
// The free functions add what C++20's atomic_ref lacks (min, max) and keep call sites short.
#pragma once

#include <disc/core/config.hpp>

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

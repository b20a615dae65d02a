// Several independent parallel loops as one launch.
//
// A frame of the mapper runs hundreds of small loops, and on CUDA each costs a kernel launch of
// about 4 us of CPU time whatever its size (bench/core/launch.cpp). Loops that do not depend on
// each other (gathers of several arrays by one map, fills of several buffers) can share one
// launch: for_each_indices gives each loop its own blocks of one grid. The host runs them one
// after the other, each in parallel.
#pragma once

#include <disc/core/algorithm.hpp>

#include <array>
#include <cstddef>
#include <utility>

namespace disc {

/// One loop of for_each_indices: f(i) for every i in [0, n).
template <class F>
struct index_loop {
  std::size_t n;
  F f;
};
template <class F>
index_loop(std::size_t, F) -> index_loop<F>;

/// out[i] = in[map[i]] as a loop of for_each_indices (sizes checked as disc::gather does).
template <viewable Map, viewable In, viewable Out>
auto gather_loop(Map&& map_arg, In&& in_arg, Out&& out_arg) {
  auto map = as_view(map_arg);
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(map.size(), out.size(), "disc::gather_loop", "map", "out");
  return index_loop{
      out.size(), detail::gather_element<decltype(map), decltype(in), decltype(out)>{map, in, out}};
}

namespace detail {
template <class In, class Out>
struct copy_element {
  In in;
  Out out;
  DISC_HD void operator()(std::size_t i) const { out[i] = in[i]; }
};
}  // namespace detail

/// out[i] = in[i] as a loop of for_each_indices (equal sizes).
template <viewable In, viewable Out>
auto copy_loop(In&& in_arg, Out&& out_arg) {
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(in.size(), out.size(), "disc::copy_loop", "in", "out");
  return index_loop{out.size(), detail::copy_element<decltype(in), decltype(out)>{in, out}};
}

/// out[i] = value as a loop of for_each_indices.
template <viewable Out>
auto fill_loop(Out&& out_arg, const std::remove_const_t<element_t<Out>>& value) {
  auto out = as_view(out_arg);
  using T = std::remove_const_t<element_t<Out>>;
  return index_loop{out.size(), detail::fill_element<decltype(out), T>{out, value}};
}

/// out[i] = start + i * step as a loop of for_each_indices.
template <viewable Out, class T = element_t<Out>>
auto sequence_loop(Out&& out_arg, T start = T(0), T step = T(1)) {
  auto out = as_view(out_arg);
  return index_loop{out.size(), detail::sequence_element<decltype(out), T>{out, start, step}};
}

namespace detail {

inline constexpr unsigned fused_block = 256;

/// The blocks loop k gets: enough for one element a thread, at most 2^20 (the loop strides).
inline unsigned fused_blocks_for(std::size_t n) {
  const std::size_t b = (n + fused_block - 1) / fused_block;
  return static_cast<unsigned>(b < (std::size_t{1} << 20) ? b : (std::size_t{1} << 20));
}

#if DISC_HAS_CUDA
/// Block `b` of the `blocks` that loop `loop` owns runs its share of the loop.
template <class F>
__device__ void run_fused_block(const index_loop<F>& loop, unsigned b, unsigned blocks) {
  const std::size_t stride = std::size_t{blocks} * blockDim.x;
  for (std::size_t i = std::size_t{b} * blockDim.x + threadIdx.x; i < loop.n; i += stride)
    loop.f(i);
}

template <std::size_t... K, class... F>
__device__ void run_fused(std::index_sequence<K...>,
                          const std::array<unsigned, sizeof...(F) + 1>& first,
                          const index_loop<F>&... loops) {
  const unsigned b = blockIdx.x;
  ((b >= first[K] && b < first[K + 1]
        ? run_fused_block(loops, b - first[K], first[K + 1] - first[K])
        : void()),
   ...);
}

template <class... F>
__global__ void fused_for_each_kernel(std::array<unsigned, sizeof...(F) + 1> first,
                                      index_loop<F>... loops) {
  run_fused(std::index_sequence_for<F...>{}, first, loops...);
}

template <class... F>
void launch_fused(const cuda& policy, const index_loop<F>&... loops) {
  std::array<unsigned, sizeof...(F) + 1> first{};
  std::size_t k = 0;
  ((first[k + 1] = first[k] + fused_blocks_for(loops.n), ++k), ...);
  if (first.back() == 0) return;
  fused_for_each_kernel<<<first.back(), fused_block, 0, policy.stream()>>>(first, loops...);
  check_cuda(cudaGetLastError(), "disc::for_each_indices", "kernel launch");
}
#endif

template <class... F>
void launch_fused(const host& policy, const index_loop<F>&... loops) {
  ((loops.n > 0 ? launch_for_each(policy, loops.n, loops.f, "disc::for_each_indices") : void()),
   ...);
}

}  // namespace detail

/// Runs every loop: loops[k].f(i) for each i in [0, loops[k].n), all in parallel and in no
/// particular order, so no loop may read what another writes. One kernel launch on CUDA (none
/// when every loop is empty).
template <execution_policy P, class... F>
void for_each_indices(const P& policy, const index_loop<F>&... loops) {
  static_assert(sizeof...(F) > 0, "disc::for_each_indices needs at least one loop");
  detail::launch_fused(policy, loops...);
}

}  // namespace disc

// Element-wise bulk primitives: parallel loops, transforms, fills, gathers and compaction.
//
// Every function takes the execution policy first and views that the policy can access. Functors
// run in parallel on either backend, so they are DISC_HD (or __host__ __device__ lambdas under
// nvcc), must not throw, and must not depend on the order of calls. Calls with disc::cuda are
// asynchronous on the policy's stream unless they return a value to the host.
#pragma once

#include <disc/core/detail/checks.hpp>
#include <disc/core/detail/thrust_policy.hpp>
#include <disc/core/detail/value_calls.hpp>
#include <disc/core/execution.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/view.hpp>

#include <thrust/copy.h>
#include <thrust/for_each.h>
#include <thrust/iterator/counting_iterator.h>
#include <thrust/iterator/transform_iterator.h>

#include <cstddef>
#include <string>
#include <string_view>

namespace disc {

namespace detail {

/// The host runs parallel loops through Thrust's OpenMP system.
template <class F>
void launch_for_each(const host& policy, std::size_t n, F f, std::string_view where) {
  with_thrust(policy, where, [&](auto&& tp) {
    thrust::for_each_n(tp, thrust::counting_iterator<std::size_t>(0), n, f);
  });
}

#if DISC_HAS_CUDA
template <class F>
__global__ void for_each_index_kernel(std::size_t n, F f) {
  const std::size_t stride = std::size_t{gridDim.x} * blockDim.x;
  for (std::size_t i = std::size_t{blockIdx.x} * blockDim.x + threadIdx.x; i < n; i += stride)
    f(i);
}

/// On CUDA a parallel loop is one kernel launch: through Thrust and CUB each launch made ten more
/// runtime calls (device and error queries), and a frame makes hundreds of launches that its CPU
/// time is bound by (bench/core/launch.cpp, docs/benchmarks.md).
template <class F>
void launch_for_each(const cuda& policy, std::size_t n, F f, std::string_view where) {
  constexpr unsigned block = 256;
  const std::size_t blocks = (n + block - 1) / block;
  const auto grid = static_cast<unsigned>(blocks < (1u << 30) ? blocks : (1u << 30));
  for_each_index_kernel<<<grid, block, 0, policy.stream()>>>(n, f);
  check_cuda(cudaGetLastError(), where, "kernel launch");
}
#endif

template <class In, class Out, class F>
struct transform_element {
  In in;
  Out out;
  F f;
  DISC_HD void operator()(std::size_t i) const { out[i] = f(in[i]); }
};
template <class Out, class T>
struct fill_element {
  Out out;
  T value;
  DISC_HD void operator()(std::size_t i) const { out[i] = value; }
};
template <class Out, class T>
struct sequence_element {
  Out out;
  T start, step;
  DISC_HD void operator()(std::size_t i) const { out[i] = start + step * static_cast<T>(i); }
};
template <class Map, class In, class Out>
struct gather_element {
  Map map;
  In in;
  Out out;
  DISC_HD void operator()(std::size_t i) const { out[i] = in[map[i]]; }
};
template <class In, class Map, class Out>
struct scatter_element {
  In in;
  Map map;
  Out out;
  DISC_HD void operator()(std::size_t i) const { out[map[i]] = in[i]; }
};

}  // namespace detail

/// Calls `f(i)` for every i in [0, n), in parallel and in no particular order.
template <execution_policy P, class F>
void for_each_index(const P& policy, std::size_t n, F f) {
  if (n == 0) return;
  detail::launch_for_each(policy, n, f, "disc::for_each_index");
}

/// out[i] = f(in[i]). `in` and `out` have equal sizes and may be the same view.
template <execution_policy P, viewable In, viewable Out, class F>
void transform(const P& policy, In&& in_arg, Out&& out_arg, F f) {
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(in.size(), out.size(), "disc::transform", "in", "out");
  if (in.empty()) return;
  detail::launch_for_each(policy, in.size(),
                          detail::transform_element<decltype(in), decltype(out), F>{in, out, f},
                          "disc::transform");
}

/// out[i] = value for every element.
template <execution_policy P, viewable Out>
void fill(const P& policy, Out&& out_arg, const std::remove_const_t<element_t<Out>>& value) {
  auto out = as_view(out_arg);
  if (out.empty()) return;
  using T = std::remove_const_t<element_t<Out>>;
  detail::launch_for_each(policy, out.size(), detail::fill_element<decltype(out), T>{out, value},
                          "disc::fill");
}

/// out[i] = start + i * step.
template <execution_policy P, viewable Out, class T = element_t<Out>>
void sequence(const P& policy, Out&& out_arg, T start = T(0), T step = T(1)) {
  auto out = as_view(out_arg);
  if (out.empty()) return;
  detail::launch_for_each(policy, out.size(),
                          detail::sequence_element<decltype(out), T>{out, start, step},
                          "disc::sequence");
}

/// dst[i] = src[i]; both views are in the policy's memory space and have equal sizes. For copies
/// between host and device memory see disc/core/copy.hpp.
template <execution_policy P, viewable Src, viewable Dst>
void copy(const P& policy, Src&& src_arg, Dst&& dst_arg) {
  auto src = as_view(src_arg);
  auto dst = as_view(dst_arg);
  detail::require_equal_sizes(src.size(), dst.size(), "disc::copy", "src", "dst");
  if (src.empty()) return;
  detail::with_thrust(policy, "disc::copy",
                      [&](auto&& tp) { thrust::copy(tp, src.begin(), src.end(), dst.begin()); });
}

/// out[i] = in[map[i]]. `map` and `out` have equal sizes; every map entry is < in.size()
/// (checked only by the caller: indices are not scanned).
template <execution_policy P, viewable Map, viewable In, viewable Out>
void gather(const P& policy, Map&& map_arg, In&& in_arg, Out&& out_arg) {
  auto map = as_view(map_arg);
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(map.size(), out.size(), "disc::gather", "map", "out");
  if (map.empty()) return;
  detail::launch_for_each(
      policy, map.size(),
      detail::gather_element<decltype(map), decltype(in), decltype(out)>{map, in, out},
      "disc::gather");
}

/// out[map[i]] = in[i]. `map` and `in` have equal sizes; map entries are < out.size() and
/// distinct (with duplicates one of the writes wins, unspecified which).
template <execution_policy P, viewable In, viewable Map, viewable Out>
void scatter(const P& policy, In&& in_arg, Map&& map_arg, Out&& out_arg) {
  auto in = as_view(in_arg);
  auto map = as_view(map_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(in.size(), map.size(), "disc::scatter", "in", "map");
  if (in.empty()) return;
  detail::launch_for_each(
      policy, in.size(),
      detail::scatter_element<decltype(in), decltype(map), decltype(out)>{in, map, out},
      "disc::scatter");
}

/// Copies, in order, the elements with pred(x) true to the front of `out` and returns how many.
/// `out` must hold in.size() elements. Blocks until the count is known.
template <execution_policy P, viewable In, viewable Out, class Pred>
std::size_t copy_if(const P& policy, In&& in_arg, Out&& out_arg, Pred pred) {
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_capacity(in.size(), out.size(), "disc::copy_if", "out");
  if (in.empty()) return 0;
  return detail::select_range(policy, "disc::copy_if", in.begin(), in.size(), out.begin(), pred);
}

/// Copies, in order, in[i] where pred(stencil[i]) to the front of `out`; returns how many.
template <execution_policy P, viewable In, viewable Stencil, viewable Out, class Pred>
std::size_t copy_if(const P& policy, In&& in_arg, Stencil&& stencil_arg, Out&& out_arg, Pred pred) {
  auto in = as_view(in_arg);
  auto stencil = as_view(stencil_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(in.size(), stencil.size(), "disc::copy_if", "in", "stencil");
  detail::require_capacity(in.size(), out.size(), "disc::copy_if", "out");
  if (in.empty()) return 0;
  return detail::select_flagged_range(policy, "disc::copy_if", in.begin(), stencil.begin(),
                                      in.size(), out.begin(), pred);
}

/// Compaction of an index range: writes, ascending, every i in [0, n) with pred(i) to `out`
/// and returns how many. `out` must hold n elements.
template <execution_policy P, viewable Out, class Pred>
std::size_t select_indices(const P& policy, std::size_t n, Out&& out_arg, Pred pred) {
  using I = std::remove_const_t<element_t<Out>>;
  auto out = as_view(out_arg);
  detail::require_capacity(n, out.size(), "disc::select_indices", "out");
  if (n == 0) return 0;
  return detail::select_range(policy, "disc::select_indices", thrust::counting_iterator<I>(0), n,
                              out.begin(), pred);
}

namespace detail {
/// select_indices when the caller knows how many i in [0, n) satisfy pred: `out` holds exactly
/// that many (the precondition; checked, with a wait, only in builds without NDEBUG). Nothing is
/// read back, so the call does not block.
template <execution_policy P, viewable Out, class Pred>
void select_indices_known(const P& policy, std::size_t n, Out&& out_arg, Pred pred) {
  using I = std::remove_const_t<element_t<Out>>;
  auto out = as_view(out_arg);
#ifndef NDEBUG
  // A wrong census would leave slots of out unwritten or write past its end.
  const std::size_t found =
      n == 0 ? 0
             : reduce_range(policy, "disc::select_indices",
                            thrust::make_transform_iterator(thrust::counting_iterator<I>(0),
                                                            count_of<Pred>{pred}),
                            n, std::size_t{0}, plus{});
  require(found == out.size(), "disc::select_indices",
          "internal error: the caller's count is " + std::to_string(out.size()) + " but "
              + std::to_string(found) + " indices satisfy the predicate");
#endif
  if (n == 0 || out.empty()) return;
  select_range_known(policy, "disc::select_indices", thrust::counting_iterator<I>(0), n,
                     out.begin(), pred);
}

/// select_indices with the count written to count[0] (in the policy's memory) instead of
/// returned, for a caller that reads it later beside other values: nothing waits.
template <execution_policy P, viewable Out, class Pred>
void select_indices_into(const P& policy, std::size_t n, Out&& out_arg, Pred pred,
                         view<std::int64_t> count) {
  using I = std::remove_const_t<element_t<Out>>;
  auto out = as_view(out_arg);
  require_capacity(n, out.size(), "disc::select_indices", "out");
  require(!count.empty(), "disc::select_indices", "the count view is empty");
  if (n == 0) {
    fill(policy, count.first(1), std::int64_t{0});
    return;
  }
  select_range_into(policy, "disc::select_indices", thrust::counting_iterator<I>(0), n, out.begin(),
                    pred, count.data());
}
}  // namespace detail

/// The number of elements with pred(x) true. Blocks until it is known.
template <execution_policy P, viewable In, class Pred>
std::size_t count_if(const P& policy, In&& in_arg, Pred pred) {
  auto in = as_view(in_arg);
  if (in.empty()) return 0;
  auto counts = thrust::make_transform_iterator(in.begin(), detail::count_of<Pred>{pred});
  return detail::reduce_range(policy, "disc::count_if", counts, in.size(), std::size_t{0}, plus{});
}

}  // namespace disc

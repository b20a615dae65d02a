// Reductions and scans.
//
// Operators must be associative (and, for reduce and reduce_by_key, commutative): the backends
// combine elements in different orders, so floating-point results may differ in the last bits
// between disc::host and disc::cuda.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/core/detail/thrust_policy.hpp>
#include <disc/core/detail/value_calls.hpp>
#include <disc/core/functional.hpp>
#include <disc/core/view.hpp>

#include <thrust/iterator/counting_iterator.h>
#include <thrust/iterator/transform_iterator.h>
#include <thrust/reduce.h>
#include <thrust/scan.h>

#if DISC_HAS_CUDA
#include <cub/device/device_scan.cuh>
#endif

#include <cstddef>
#include <type_traits>

namespace disc {

/// op-reduction of `in` starting from `init`. Blocks until the result is known.
template <execution_policy P, viewable In, class T, class Op = plus>
T reduce(const P& policy, In&& in_arg, T init, Op op = {}) {
  auto in = as_view(in_arg);
  if (in.empty()) return init;
  return detail::reduce_range(policy, "disc::reduce", in.begin(), in.size(), init, op);
}

/// op-reduction of f(i) for i in [0, n) starting from `init`. Blocks until the result is known.
template <execution_policy P, class F, class T, class Op = plus>
T transform_reduce(const P& policy, std::size_t n, F f, T init, Op op = {}) {
  if (n == 0) return init;
  auto first = thrust::make_transform_iterator(thrust::counting_iterator<std::size_t>(0), f);
  return detail::reduce_range(policy, "disc::transform_reduce", first, n, init, op);
}

/// transform_reduce written to result[0] (memory of the policy) instead of returned: the host
/// does not wait (read it later, e.g. with read_each beside other values).
template <execution_policy P, class F, class T, class Op = plus>
void transform_reduce_into(const P& policy, std::size_t n, F f, T init, Op op, view<T> result) {
  require(!result.empty(), "disc::transform_reduce_into", "the result view is empty");
  if (n == 0) {
    fill(policy, result.first(1), init);
    return;
  }
  auto first = thrust::make_transform_iterator(thrust::counting_iterator<std::size_t>(0), f);
  detail::reduce_range_into(policy, "disc::transform_reduce_into", first, n, init, op,
                            result.data());
}

/// out[i] = in[0] op ... op in[i]. `in` and `out` have equal sizes and may be the same view.
/// On CUDA a short input is scanned by one block in one launch (detail/single_block.hpp), a
/// longer one by CUB's DeviceScan, called directly: through Thrust a scan made some 40 runtime
/// calls, and a frame makes about ten such scans.
template <execution_policy P, viewable In, viewable Out, class Op = plus>
void inclusive_scan(const P& policy, In&& in_arg, Out&& out_arg, Op op = {}) {
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(in.size(), out.size(), "disc::inclusive_scan", "in", "out");
  if (in.empty()) return;
#if DISC_HAS_CUDA
  if constexpr (is_cuda_policy_v<P>) {
    using V = detail::value_of<decltype(in.begin())>;
    using T = std::decay_t<std::invoke_result_t<Op&, V, V>>;
    if (detail::single_block_scan_fits<T>(in.size()))
      return detail::single_block_scan<false>(policy.stream(), "disc::inclusive_scan", in.begin(),
                                              out.begin(), in.size(), T{}, op);
    detail::cub_run(policy, "disc::inclusive_scan", "cub::DeviceScan::InclusiveScan", 0,
                    [&](void* temp, std::size_t& bytes, unsigned char*) {
                      return cub::DeviceScan::InclusiveScan(temp, bytes, in.begin(), out.begin(),
                                                            op, in.size(), policy.stream());
                    });
    return;
  }
#endif
  detail::with_thrust(policy, "disc::inclusive_scan", [&](auto&& tp) {
    thrust::inclusive_scan(tp, in.begin(), in.end(), out.begin(), op);
  });
}

/// out[0] = init, out[i] = init op in[0] op ... op in[i-1]. Equal sizes; may be in place.
template <execution_policy P, viewable In, viewable Out, class T, class Op = plus>
void exclusive_scan(const P& policy, In&& in_arg, Out&& out_arg, T init, Op op = {}) {
  auto in = as_view(in_arg);
  auto out = as_view(out_arg);
  detail::require_equal_sizes(in.size(), out.size(), "disc::exclusive_scan", "in", "out");
  if (in.empty()) return;
#if DISC_HAS_CUDA
  if constexpr (is_cuda_policy_v<P>) {
    if (detail::single_block_scan_fits<T>(in.size()))
      return detail::single_block_scan<true>(policy.stream(), "disc::exclusive_scan", in.begin(),
                                             out.begin(), in.size(), init, op);
    detail::cub_run(policy, "disc::exclusive_scan", "cub::DeviceScan::ExclusiveScan", 0,
                    [&](void* temp, std::size_t& bytes, unsigned char*) {
                      return cub::DeviceScan::ExclusiveScan(temp, bytes, in.begin(), out.begin(),
                                                            op, init, in.size(), policy.stream());
                    });
    return;
  }
#endif
  detail::with_thrust(policy, "disc::exclusive_scan", [&](auto&& tp) {
    thrust::exclusive_scan(tp, in.begin(), in.end(), out.begin(), init, op);
  });
}

/// For each run of equal consecutive keys, writes the key to `keys_out` and the op-reduction of
/// its values to `values_out`; returns the number of runs. Outputs must hold keys.size()
/// elements. Blocks until the count is known. With an `eq` under which distinct keys are equal,
/// which key of a run is written is unspecified (the backends differ).
template <execution_policy P, viewable KeysIn, viewable ValuesIn, viewable KeysOut,
          viewable ValuesOut, class Op = plus, class Eq = equal_to>
std::size_t reduce_by_key(const P& policy, KeysIn&& keys_arg, ValuesIn&& values_arg,
                          KeysOut&& keys_out_arg, ValuesOut&& values_out_arg, Op op = {},
                          Eq eq = {}) {
  auto keys = as_view(keys_arg);
  auto values = as_view(values_arg);
  auto keys_out = as_view(keys_out_arg);
  auto values_out = as_view(values_out_arg);
  constexpr const char* where = "disc::reduce_by_key";
  detail::require_equal_sizes(keys.size(), values.size(), where, "keys", "values");
  detail::require_capacity(keys.size(), keys_out.size(), where, "keys_out");
  detail::require_capacity(keys.size(), values_out.size(), where, "values_out");
  if (keys.empty()) return 0;
  return detail::with_thrust(policy, where, [&](auto&& tp) {
    auto ends = thrust::reduce_by_key(tp, keys.begin(), keys.end(), values.begin(),
                                      keys_out.begin(), values_out.begin(), eq, op);
    return static_cast<std::size_t>(ends.first - keys_out.begin());
  });
}

}  // namespace disc

// The bulk calls that hand one value back to the host (reductions, counts of a compaction), on
// both backends. The host runs Thrust's OpenMP system. On CUDA, CUB is called directly: through
// Thrust each such call synchronised the stream twice and made 44-53 runtime calls (launch
// set-up, error polls); through CUB it makes 33-38, with one copy of the result and one
// synchronisation (bench/support/trace_primitives.cpp; docs/benchmarks.md, session 15).
#pragma once

#include <disc/core/buffer.hpp>
#include <disc/core/detail/single_block.hpp>
#include <disc/core/detail/staging.hpp>
#include <disc/core/detail/thrust_policy.hpp>

#include <thrust/copy.h>
#include <thrust/reduce.h>

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <type_traits>
#include <utility>

#if DISC_HAS_CUDA
#include <cub/device/device_reduce.cuh>
#include <cub/device/device_select.cuh>
#endif

namespace disc::detail {

/// 1 for an element with pred(x), else 0: count_if as a reduction.
template <class Pred>
struct count_of {
  Pred pred;
  template <class X>
  DISC_HD std::size_t operator()(const X& x) const {
    return pred(x) ? 1 : 0;
  }
};

#if DISC_HAS_CUDA
/// Runs a CUB algorithm `run(temp, temp_bytes, head)` on the policy's stream without waiting:
/// its temporaries follow `head_bytes` (a multiple of 256, keeping them aligned) of device
/// scratch for what the call leaves in device memory. The scratch is returned; freeing it is
/// stream-ordered.
template <class Run>
buffer<unsigned char, device_memory> cub_run(const cuda& policy, std::string_view where,
                                             std::string_view call, std::size_t head_bytes,
                                             Run run) {
  std::size_t temp_bytes = 0;
  check_cuda(run(nullptr, temp_bytes, nullptr), where, call);
  buffer<unsigned char, device_memory> scratch(policy, head_bytes + temp_bytes);
  check_cuda(run(scratch.data() + head_bytes, temp_bytes, scratch.data()), where, call);
  return scratch;
}

/// Runs a CUB algorithm `run(temp, temp_bytes, result)` that leaves one value of type R in device
/// memory, and returns it: CUB's temporaries and the result share one block of the policy's
/// memory, then one copy back and one synchronisation.
template <class R, class Run>
R cub_value(const cuda& policy, std::string_view where, std::string_view call, Run run) {
  static_assert(sizeof(R) <= 256);
  const auto scratch =
      cub_run(policy, where, call, 256, [&](void* temp, std::size_t& bytes, unsigned char* head) {
        return run(temp, bytes, reinterpret_cast<R*>(head));
      });
  R value{};
  read_staged(policy.stream(), scratch.data(), sizeof(R), &value, where);
  return value;
}

/// A one-block selection (single_block.hpp) of short input whose count comes back to the host.
template <class V, class Source, class Out>
std::size_t single_block_select_count(const cuda& policy, std::string_view where, Source src,
                                      std::size_t n, Out out) {
  buffer<std::int64_t, device_memory> count(policy, 1);
  single_block_select<V>(policy.stream(), where, src, n, out, count.data());
  std::int64_t value = 0;
  read_staged(policy.stream(), count.data(), sizeof value, &value, where);
  return static_cast<std::size_t>(value);
}

template <class It>
using value_of = std::remove_cvref_t<decltype(*std::declval<It>())>;
#endif

/// op-reduction of [first, first + n) from `init`.
template <class It, class T, class Op>
T reduce_range(const host& policy, std::string_view where, It first, std::size_t n, T init, Op op) {
  return with_thrust(policy, where, [&](auto&& tp) {
    return thrust::reduce(tp, first, first + static_cast<std::ptrdiff_t>(n), init, op);
  });
}

/// reduce_range written to result[0] (memory of the policy) instead of returned: on CUDA the
/// value stays on the device and the host does not wait.
template <class It, class T, class Op>
void reduce_range_into(const host& policy, std::string_view where, It first, std::size_t n, T init,
                       Op op, T* result) {
  *result = reduce_range(policy, where, first, n, init, op);
}

/// Writes, in order, the elements x of [first, first + n) with pred(x) to `out` and returns how
/// many.
template <class It, class Out, class Pred>
std::size_t select_range(const host& policy, std::string_view where, It first, std::size_t n,
                         Out out, Pred pred) {
  return with_thrust(policy, where, [&](auto&& tp) {
    return static_cast<std::size_t>(
        thrust::copy_if(tp, first, first + static_cast<std::ptrdiff_t>(n), out, pred) - out);
  });
}

/// select_range for a caller that knows the count: nothing is read back.
template <class It, class Out, class Pred>
void select_range_known(const host& policy, std::string_view where, It first, std::size_t n,
                        Out out, Pred pred) {
  static_cast<void>(select_range(policy, where, first, n, out, pred));
}

/// select_range with the count written to count[0] (memory of the policy) instead of returned:
/// on CUDA it stays on the device and the host does not wait.
template <class It, class Out, class Pred>
void select_range_into(const host& policy, std::string_view where, It first, std::size_t n, Out out,
                       Pred pred, std::int64_t* count) {
  *count = static_cast<std::int64_t>(select_range(policy, where, first, n, out, pred));
}

/// Writes, in order, first[i] for the i in [0, n) with pred(flags[i]) to `out`; returns how
/// many.
template <class It, class Flags, class Out, class Pred>
std::size_t select_flagged_range(const host& policy, std::string_view where, It first, Flags flags,
                                 std::size_t n, Out out, Pred pred) {
  return with_thrust(policy, where, [&](auto&& tp) {
    return static_cast<std::size_t>(
        thrust::copy_if(tp, first, first + static_cast<std::ptrdiff_t>(n), flags, out, pred) - out);
  });
}

#if DISC_HAS_CUDA
template <class It, class T, class Op>
T reduce_range(const cuda& policy, std::string_view where, It first, std::size_t n, T init, Op op) {
  return cub_value<T>(
      policy, where, "cub::DeviceReduce::Reduce", [&](void* temp, std::size_t& bytes, T* result) {
        return cub::DeviceReduce::Reduce(temp, bytes, first, result, n, op, init, policy.stream());
      });
}

template <class It, class Out, class Pred>
std::size_t select_range(const cuda& policy, std::string_view where, It first, std::size_t n,
                         Out out, Pred pred) {
  if (single_block_fits<value_of<It>>(n))
    return single_block_select_count<value_of<It>>(policy, where,
                                                   select_if_source<It, Pred>{first, pred}, n, out);
  return static_cast<std::size_t>(cub_value<std::int64_t>(
      policy, where, "cub::DeviceSelect::If",
      [&](void* temp, std::size_t& bytes, std::int64_t* count) {
        return cub::DeviceSelect::If(temp, bytes, first, out, count, static_cast<std::int64_t>(n),
                                     pred, policy.stream());
      }));
}

template <class It, class T, class Op>
void reduce_range_into(const cuda& policy, std::string_view where, It first, std::size_t n, T init,
                       Op op, T* result) {
  cub_run(policy, where, "cub::DeviceReduce::Reduce", 0,
          [&](void* temp, std::size_t& bytes, unsigned char*) {
            return cub::DeviceReduce::Reduce(temp, bytes, first, result, n, op, init,
                                             policy.stream());
          });
}

template <class It, class Out, class Pred>
void select_range_known(const cuda& policy, std::string_view where, It first, std::size_t n,
                        Out out, Pred pred) {
  if (single_block_fits<value_of<It>>(n))
    return single_block_select<value_of<It>>(
        policy.stream(), where, select_if_source<It, Pred>{first, pred}, n, out, nullptr);
  cub_run(policy, where, "cub::DeviceSelect::If", 256,
          [&](void* temp, std::size_t& bytes, unsigned char* head) {
            return cub::DeviceSelect::If(temp, bytes, first, out,
                                         reinterpret_cast<std::int64_t*>(head),
                                         static_cast<std::int64_t>(n), pred, policy.stream());
          });
}

template <class It, class Out, class Pred>
void select_range_into(const cuda& policy, std::string_view where, It first, std::size_t n, Out out,
                       Pred pred, std::int64_t* count) {
  if (single_block_fits<value_of<It>>(n))
    return single_block_select<value_of<It>>(
        policy.stream(), where, select_if_source<It, Pred>{first, pred}, n, out, count);
  cub_run(policy, where, "cub::DeviceSelect::If", 0,
          [&](void* temp, std::size_t& bytes, unsigned char*) {
            return cub::DeviceSelect::If(temp, bytes, first, out, count,
                                         static_cast<std::int64_t>(n), pred, policy.stream());
          });
}

template <class It, class Flags, class Out, class Pred>
std::size_t select_flagged_range(const cuda& policy, std::string_view where, It first, Flags flags,
                                 std::size_t n, Out out, Pred pred) {
  if (single_block_fits<value_of<It>>(n))
    return single_block_select_count<value_of<It>>(
        policy, where, select_flagged_source<It, Flags, Pred>{first, flags, pred}, n, out);
  return static_cast<std::size_t>(cub_value<std::int64_t>(
      policy, where, "cub::DeviceSelect::FlaggedIf",
      [&](void* temp, std::size_t& bytes, std::int64_t* count) {
        return cub::DeviceSelect::FlaggedIf(temp, bytes, first, flags, out, count,
                                            static_cast<std::int64_t>(n), pred, policy.stream());
      }));
}
#endif

}  // namespace disc::detail

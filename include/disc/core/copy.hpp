// Copies between host and device memory.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/core/execution.hpp>

#include <cstring>
#include <span>
#include <type_traits>
#include <vector>

namespace disc {

/// dst[i] = src[i] where either side may be host or device memory (any mix the policy can reach:
/// with disc::host both are host memory). With disc::cuda the copy is ordered on the stream; a
/// copy into pageable host memory has completed when the call returns, others may still run.
template <execution_policy P, viewable Src, viewable Dst>
void copy_any(const P& policy, Src&& src_arg, Dst&& dst_arg) {
  auto src = as_view(src_arg);
  auto dst = as_view(dst_arg);
  using T = std::remove_const_t<element_t<Src>>;
  static_assert(std::is_same_v<T, std::remove_const_t<element_t<Dst>>>,
                "disc::copy_any copies between views of one element type");
  detail::require_equal_sizes(src.size(), dst.size(), "disc::copy_any", "src", "dst");
  if (src.empty()) return;
  if constexpr (is_cuda_policy_v<P>) {
#if DISC_HAS_CUDA
    check_cuda(cudaMemcpyAsync(dst.data(), src.data(), src.size_bytes(), cudaMemcpyDefault,
                               policy.stream()),
               "disc::copy_any", "cudaMemcpyAsync");
#endif
  } else {
    copy(policy, src, dst);
  }
}

/// A host copy of `src` (in the policy's memory space). Waits for the policy's stream first, so
/// the result reflects all work enqueued before the call.
template <execution_policy P, viewable Src>
std::vector<std::remove_const_t<element_t<Src>>> to_host(const P& policy, Src&& src_arg) {
  auto src = as_view(src_arg);
  std::vector<std::remove_const_t<element_t<Src>>> out(src.size());
  copy_any(policy, src, view(out));
  policy.synchronize();
  return out;
}

/// A buffer in the policy's memory space holding a copy of the host range `src`.
template <execution_policy P, viewable Src>
buffer<std::remove_const_t<element_t<Src>>, memory_space_t<P>> to_buffer(const P& policy,
                                                                         Src&& src_arg) {
  auto src = as_view(src_arg);
  buffer<std::remove_const_t<element_t<Src>>, memory_space_t<P>> out(policy, src.size());
  copy_any(policy, src, out.view());
  return out;
}

}  // namespace disc

// Copies between host and device memory.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/detail/checks.hpp>
#include <disc/core/detail/staging.hpp>
#include <disc/core/execution.hpp>

#include <cstring>
#include <span>
#include <tuple>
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
  using T = std::remove_const_t<element_t<Src>>;
  std::vector<T> out(src.size());
#if DISC_HAS_CUDA
  // A small read (a count, a few flags) goes through page-locked staging.
  if constexpr (is_cuda_policy_v<P> && std::is_trivially_copyable_v<T>) {
    if (!src.empty() && src.size_bytes() <= detail::staging_block::capacity) {
      detail::read_staged(policy.stream(), src.data(), src.size_bytes(), out.data(),
                          "disc::to_host");
      return out;
    }
  }
#endif
  copy_any(policy, src, view(out));
  policy.synchronize();
  return out;
}

namespace detail {
/// Bytes from `offset` up to the next multiple of `align`.
constexpr std::size_t align_up(std::size_t offset, std::size_t align) {
  return (offset + align - 1) / align * align;
}
}  // namespace detail

/// The first element of each of the views `one...` (memory of the policy; trivially copyable),
/// all read back with one wait for the policy: on CUDA, one asynchronous copy each into the
/// thread's page-locked staging block, then one stream synchronisation, where to_host would make
/// a round trip per value. The values reflect all work enqueued before the call. Throws
/// disc::error for an empty view.
template <execution_policy P, class... T>
std::tuple<std::remove_const_t<T>...> read_each(const P& policy, view<T>... one) {
  static_assert((std::is_trivially_copyable_v<T> && ...));
  (require(!one.empty(), "disc::read_each", "a view to read is empty"), ...);
  if constexpr (is_cuda_policy_v<P>) {
#if DISC_HAS_CUDA
    static_assert((sizeof(T) + ... + (alignof(std::max_align_t) * sizeof...(T)))
                      <= detail::staging_block::capacity,
                  "disc::read_each: the values exceed the staging block");
    unsigned char* stage = detail::staging_block::get();
    std::size_t at[sizeof...(T)];
    std::size_t next = 0, k = 0;
    ((at[k] = detail::align_up(next, alignof(T)), next = at[k++] + sizeof(T)), ...);
    k = 0;
    (check_cuda(cudaMemcpyAsync(stage + at[k++], one.data(), sizeof(T), cudaMemcpyDeviceToHost,
                                policy.stream()),
                "disc::read_each", "cudaMemcpyAsync"),
     ...);
    policy.synchronize();
    k = 0;
    return {[&] {
      std::remove_const_t<T> v{};
      std::memcpy(&v, stage + at[k++], sizeof(T));
      return v;
    }()...};
#endif
  } else {
    static_cast<void>(policy);
    return {one[0]...};
  }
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

// Checks that a view's memory is reachable by the policy that is about to touch it, so that a
// host vector handed to a disc::cuda call fails with a clear error instead of a faulting kernel.
#pragma once

#include <disc/core/execution.hpp>
#include <disc/core/view.hpp>

#include <string>
#include <string_view>

namespace disc::detail {

#if DISC_HAS_CUDA
/// The CUDA memory type of `p` (cudaMemoryTypeUnregistered for ordinary host memory).
inline cudaMemoryType memory_type_of(const void* p) {
  cudaPointerAttributes attributes{};
  if (cudaPointerGetAttributes(&attributes, p) != cudaSuccess) {
    (void)cudaGetLastError();
    return cudaMemoryTypeUnregistered;
  }
  return attributes.type;
}
#endif

/// Throws disc::error(where, ...) when `v` (named `name`) is not accessible to `policy`: plain
/// host memory given to disc::cuda, or device memory given to disc::host. One pointer query
/// (about a microsecond) per argument, made at public entry points only.
template <execution_policy P, class T>
void require_accessible(const P& policy, view<T> v, std::string_view where, std::string_view name) {
  (void)policy;
  if (v.empty()) return;
#if DISC_HAS_CUDA
  cudaMemoryType type = memory_type_of(v.data());
  if constexpr (is_cuda_policy_v<P>) {
    if (type == cudaMemoryTypeUnregistered) {
      throw error(where, std::string(name) +
                             " is in host memory, but disc::cuda calls need device memory "
                             "(copy it with disc::to_buffer)");
    }
  } else if (type == cudaMemoryTypeDevice) {
    throw error(where, std::string(name) +
                           " is in device memory, but disc::host calls need host memory "
                           "(copy it with disc::to_host)");
  }
#else
  (void)where;
  (void)name;
#endif
}

}  // namespace disc::detail

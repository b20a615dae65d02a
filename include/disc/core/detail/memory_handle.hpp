// How a buffer allocates, frees and copies within its memory space; one specialisation a space.
#pragma once

#include <disc/core/execution.hpp>

#include <cstddef>
#include <cstring>
#include <new>
#include <string>
#include <string_view>

namespace disc::detail {

template <class M>
struct memory_handle;

template <>
struct memory_handle<host_memory> {
  std::pmr::memory_resource* resource = nullptr;

  memory_handle() = default;
  explicit memory_handle(const host& policy) : resource(policy.resource()) {}

  void* allocate(std::size_t bytes, std::string_view where) const {
    if (bytes == 0) return nullptr;
    try {
      return resource->allocate(bytes, alignof(std::max_align_t));
    } catch (const std::bad_alloc&) {
      throw error(where, "allocating " + std::to_string(bytes) + " bytes of host memory failed");
    }
  }
  void deallocate(void* p, std::size_t bytes) const noexcept {
    resource->deallocate(p, bytes, alignof(std::max_align_t));
  }
  void copy(void* dst, const void* src, std::size_t bytes, std::string_view) const {
    if (bytes != 0) std::memcpy(dst, src, bytes);
  }
};

#if DISC_HAS_CUDA
template <>
struct memory_handle<device_memory> {
  device_memory_resource* resource = nullptr;
  cudaStream_t stream = nullptr;

  memory_handle() = default;
  explicit memory_handle(const cuda& policy)
      : resource(policy.resource()), stream(policy.stream()) {}

  void* allocate(std::size_t bytes, std::string_view) const {
    return bytes == 0 ? nullptr : resource->allocate(bytes, stream);
  }
  void deallocate(void* p, std::size_t bytes) const noexcept {
    resource->deallocate(p, bytes, stream);
  }
  void copy(void* dst, const void* src, std::size_t bytes, std::string_view where) const {
    if (bytes == 0) return;
    check_cuda(cudaMemcpyAsync(dst, src, bytes, cudaMemcpyDeviceToDevice, stream), where,
               "cudaMemcpyAsync");
  }
};
#endif

}  // namespace disc::detail

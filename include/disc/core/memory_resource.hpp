// Memory resources: where the host and CUDA backends take their memory from.
//
// The host backend uses the standard std::pmr::memory_resource. The CUDA backend uses
// disc::device_memory_resource, a stream-ordered interface in the spirit of RMM's: memory is
// allocated and freed in the order of work on a stream, so a buffer released on a stream may be
// reused by later work on it without a device-wide synchronisation.
#pragma once

#include <disc/core/error.hpp>

#include <cstddef>
#include <memory_resource>
#include <string>

namespace disc {

#if DISC_HAS_CUDA
/// Stream-ordered device memory. Implementations throw `disc::error` when memory is exhausted and
/// must accept `allocate(0, s)` (returning any pointer, possibly null).
class device_memory_resource {
 public:
  virtual ~device_memory_resource() = default;

  /// Device memory of at least `bytes` bytes, usable by work enqueued on `stream` after this call,
  /// aligned to at least 256 bytes.
  [[nodiscard]] void* allocate(std::size_t bytes, cudaStream_t stream) {
    return do_allocate(bytes, stream);
  }
  /// Returns `p` (from `allocate(bytes, ...)`) once the work already enqueued on `stream` is done.
  void deallocate(void* p, std::size_t bytes, cudaStream_t stream) noexcept {
    do_deallocate(p, bytes, stream);
  }

 private:
  virtual void* do_allocate(std::size_t bytes, cudaStream_t stream) = 0;
  virtual void do_deallocate(void* p, std::size_t bytes, cudaStream_t stream) noexcept = 0;
};

/// The default device resource: cudaMallocAsync from the current device's default memory pool.
class async_memory_resource final : public device_memory_resource {
 private:
  void* do_allocate(std::size_t bytes, cudaStream_t stream) override {
    if (bytes == 0) return nullptr;
    void* p = nullptr;
    check_cuda(cudaMallocAsync(&p, bytes, stream), "disc::async_memory_resource::allocate",
               "cudaMallocAsync of " + std::to_string(bytes) + " bytes");
    return p;
  }
  void do_deallocate(void* p, std::size_t, cudaStream_t stream) noexcept override {
    // A failure to free cannot be reported from a destructor; it would only be the echo of an
    // earlier error that was already thrown.
    if (p != nullptr) (void)cudaFreeAsync(p, stream);
  }
};

/// The process-wide default device resource (an `async_memory_resource`).
inline device_memory_resource* default_device_resource() noexcept {
  static async_memory_resource resource;
  return &resource;
}
#endif

}  // namespace disc

// Memory resources: where the host and CUDA backends take their memory from.
//
// The host backend uses the standard std::pmr::memory_resource. The CUDA backend uses
// disc::device_memory_resource, a stream-ordered interface in the spirit of RMM's: memory is
// allocated and freed in the order of work on a stream, so a buffer released on a stream may be
// reused by later work on it without a device-wide synchronisation.
#pragma once

#include <disc/core/error.hpp>

#include <bit>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <memory_resource>
#include <mutex>
#include <string>

namespace disc {

/// A thread-safe host resource that keeps freed large blocks for reuse. Bulk calls allocate
/// scratch buffers per call; served by malloc, every large one is a fresh mmap whose pages fault
/// in on first touch (measured: a fifth of a host voxelize). Blocks of 64 KiB and more are rounded
/// up to a power of two and cached, up to `max_cached_bytes` in all; smaller ones go straight to
/// the upstream resource.
class caching_host_resource final : public std::pmr::memory_resource {
 public:
  static constexpr std::size_t min_cached_block = std::size_t{1} << 16;
  static constexpr std::size_t alignment = 64;

  explicit caching_host_resource(
      std::size_t max_cached_bytes = std::size_t{1} << 32,
      std::pmr::memory_resource* upstream = std::pmr::new_delete_resource())
      : max_cached_(max_cached_bytes), upstream_(upstream) {}
  caching_host_resource(const caching_host_resource&) = delete;
  caching_host_resource& operator=(const caching_host_resource&) = delete;
  ~caching_host_resource() override { release(); }

  /// Returns every cached block to the upstream resource.
  void release() {
    std::lock_guard lock(mutex_);
    for (auto& [bytes, p] : free_)
      upstream_->deallocate(p, bytes, alignment);
    free_.clear();
    cached_ = 0;
  }
  /// Bytes held in the cache (not in use).
  std::size_t cached_bytes() const {
    std::lock_guard lock(mutex_);
    return cached_;
  }

 private:
  static std::size_t block_size(std::size_t bytes) { return std::bit_ceil(bytes); }

  void* do_allocate(std::size_t bytes, std::size_t align) override {
    if (bytes < min_cached_block || align > alignment) return upstream_->allocate(bytes, align);
    const std::size_t block = block_size(bytes);
    {
      std::lock_guard lock(mutex_);
      if (auto it = free_.find(block); it != free_.end()) {
        void* p = it->second;
        free_.erase(it);
        cached_ -= block;
        return p;
      }
    }
    return upstream_->allocate(block, alignment);
  }
  void do_deallocate(void* p, std::size_t bytes, std::size_t align) override {
    if (bytes < min_cached_block || align > alignment)
      return upstream_->deallocate(p, bytes, align);
    const std::size_t block = block_size(bytes);
    {
      std::lock_guard lock(mutex_);
      if (cached_ + block <= max_cached_) {
        free_.emplace(block, p);
        cached_ += block;
        return;
      }
    }
    upstream_->deallocate(p, block, alignment);
  }
  bool do_is_equal(const std::pmr::memory_resource& other) const noexcept override {
    return this == &other;
  }

  mutable std::mutex mutex_;
  std::multimap<std::size_t, void*> free_;
  std::size_t cached_ = 0;
  std::size_t max_cached_;
  std::pmr::memory_resource* upstream_;
};

/// The host policy's default resource: a process-wide caching_host_resource. It is never
/// destroyed, so buffers with static storage duration may outlive main safely.
inline std::pmr::memory_resource* default_host_resource() {
  alignas(caching_host_resource) static unsigned char storage[sizeof(caching_host_resource)];
  static caching_host_resource* resource =
      std::construct_at(reinterpret_cast<caching_host_resource*>(storage));
  return resource;
}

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
/// The pool's release threshold is raised so that freed memory stays in the pool: by default
/// CUDA returns it to the driver at every synchronisation, and per-frame scratch buffers would
/// then be mapped anew each frame.
class async_memory_resource final : public device_memory_resource {
 public:
  async_memory_resource() {
    int device = 0;
    check_cuda(cudaGetDevice(&device), "disc::async_memory_resource", "cudaGetDevice");
    cudaMemPool_t pool{};
    check_cuda(cudaDeviceGetDefaultMemPool(&pool, device), "disc::async_memory_resource",
               "cudaDeviceGetDefaultMemPool");
    std::uint64_t threshold = ~std::uint64_t(0);
    check_cuda(cudaMemPoolSetAttribute(pool, cudaMemPoolAttrReleaseThreshold, &threshold),
               "disc::async_memory_resource", "cudaMemPoolSetAttribute");
  }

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

/// The process-wide default device resource (an `async_memory_resource`). Throws `disc::error`
/// when no usable device or driver exists (so `disc::cuda{}` reports it instead of terminating);
/// the next call tries again.
inline device_memory_resource* default_device_resource() {
  static async_memory_resource resource;
  return &resource;
}
#endif

}  // namespace disc

// Memory resources: where the host and CUDA backends take their memory from.
//
// The host backend uses the standard std::pmr::memory_resource. The CUDA backend uses
// disc::device_memory_resource, a stream-ordered interface in the spirit of RMM's: memory is
// allocated and freed in the order of work on a stream, so a buffer released on a stream may be
// reused by later work on it without a device-wide synchronisation.
#pragma once

#include <disc/core/detail/block_cache.hpp>
#include <disc/core/error.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <memory_resource>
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
      : cache_(max_cached_bytes), upstream_(upstream) {}
  caching_host_resource(const caching_host_resource&) = delete;
  caching_host_resource& operator=(const caching_host_resource&) = delete;
  ~caching_host_resource() override { release(); }

  /// Returns every cached block to the upstream resource.
  void release() {
    cache_.drain([](std::size_t) { return true; },
                 [this](std::size_t, void* p, std::size_t bytes) {
                   upstream_->deallocate(p, bytes, alignment);
                 });
  }
  /// Bytes held in the cache (not in use).
  std::size_t cached_bytes() const { return cache_.cached_bytes(); }

 private:
  void* do_allocate(std::size_t bytes, std::size_t align) override {
    if (bytes < min_cached_block || align > alignment) return upstream_->allocate(bytes, align);
    const std::size_t block = std::bit_ceil(bytes);
    if (void* p = cache_.take(block)) return p;
    return upstream_->allocate(block, alignment);
  }
  void do_deallocate(void* p, std::size_t bytes, std::size_t align) override {
    if (bytes < min_cached_block || align > alignment)
      return upstream_->deallocate(p, bytes, align);
    const std::size_t block = std::bit_ceil(bytes);
    if (!cache_.put(block, p, block)) upstream_->deallocate(p, block, alignment);
  }
  bool do_is_equal(const std::pmr::memory_resource& other) const noexcept override {
    return this == &other;
  }

  detail::block_cache<std::size_t> cache_;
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

namespace detail {
/// The stream a cached block was freed on, and its size class. The per-thread default stream is
/// one handle for many streams (one per host thread and device), so blocks freed on it are told
/// apart by a thread number that is never reused and by the device.
struct stream_block_key {
  cudaStream_t stream;
  std::uint64_t thread;  // 0 for an explicit stream
  int device;            // -1 for an explicit stream
  std::size_t bytes;
  auto operator<=>(const stream_block_key&) const = default;
};

struct stream_block_key_hash {
  std::size_t operator()(const stream_block_key& k) const noexcept {
    std::size_t h = std::hash<const void*>{}(k.stream);
    const auto mix = [&h](std::size_t v) {
      h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    };
    mix(k.thread);
    mix(static_cast<std::size_t>(k.device));
    mix(k.bytes);
    return h;
  }
};

inline std::uint64_t thread_number() {
  static std::atomic<std::uint64_t> next{1};
  thread_local const std::uint64_t number = next.fetch_add(1, std::memory_order_relaxed);
  return number;
}

inline bool is_implicit_stream(cudaStream_t s) {
  return s == nullptr || s == cudaStreamLegacy || s == cudaStreamPerThread;
}

/// Makes `device` current for a scope.
class device_scope {
 public:
  explicit device_scope(int device) {
    int current = -1;
    if (cudaGetDevice(&current) != cudaSuccess || current == device) return;
    if (cudaSetDevice(device) == cudaSuccess) saved_ = current;
  }
  device_scope(const device_scope&) = delete;
  device_scope& operator=(const device_scope&) = delete;
  ~device_scope() {
    if (saved_ >= 0) (void)cudaSetDevice(saved_);
  }

 private:
  int saved_ = -1;
};
}  // namespace detail

/// What a caching_device_resource keeps.
struct caching_device_options {
  std::size_t max_cached_bytes = std::size_t{1} << 29;  ///< free bytes kept in all
  std::size_t max_block_bytes = std::size_t{1} << 26;   ///< larger requests pass through
  bool cache_explicit_streams = false;                  ///< see caching_device_resource
};

/// A stream-ordered cache in front of another device resource. disc's bulk calls take and return
/// scratch memory hundreds of times a frame, and each cudaMallocAsync and cudaFreeAsync is a CUDA
/// call of about a microsecond on a frame that is bound by its CPU time (docs/benchmarks.md). A
/// block freed on a stream goes to the next request of its size class (a power of two from
/// 256 bytes) on the same stream without any CUDA call: work on one stream runs in order, so its
/// next user starts after its last one ended.
///
/// By default only the implicit streams are cached (the per-thread and the legacy default
/// stream), which live as long as the process. With `cache_explicit_streams`, blocks of other
/// streams are cached too; then call `release(stream)` before destroying such a stream, or a
/// block cached for it could go to a new stream that got the same handle while the old stream's
/// work still runs. When the upstream resource fails, the cache is emptied and the request tried
/// once more.
class caching_device_resource final : public device_memory_resource {
 public:
  using options = caching_device_options;
  static constexpr std::size_t min_block = 256;

  /// Throws `disc::error` when `upstream` is null.
  explicit caching_device_resource(device_memory_resource* upstream, options o = {})
      : cache_(o.max_cached_bytes), upstream_(upstream), options_(o) {
    require(upstream != nullptr, "disc::caching_device_resource", "upstream must not be null");
  }
  caching_device_resource(const caching_device_resource&) = delete;
  caching_device_resource& operator=(const caching_device_resource&) = delete;
  ~caching_device_resource() override { release(); }

  /// Returns every cached block to the upstream resource.
  void release() {
    cache_.drain([](const key&) { return true; },
                 [this](const key& b, void* p, std::size_t n) { give_back(b, p, n); });
  }
  /// Returns the blocks cached for `stream` (for an implicit stream: this thread's, on the
  /// current device).
  void release(cudaStream_t stream) {
    const key k = key_of(0, stream);
    cache_.drain(
        [&](const key& b) {
          return b.stream == k.stream && b.thread == k.thread && b.device == k.device;
        },
        [this](const key& b, void* p, std::size_t n) { give_back(b, p, n); });
  }
  /// Bytes held in the cache (not in use).
  [[nodiscard]] std::size_t cached_bytes() const { return cache_.cached_bytes(); }

 private:
  using key = detail::stream_block_key;

  key key_of(std::size_t bytes, cudaStream_t stream) const {
    if (!detail::is_implicit_stream(stream)) return key{stream, 0, -1, bytes};
    int device = 0;
    (void)cudaGetDevice(&device);
    return key{stream, detail::thread_number(), device, bytes};
  }
  bool cached(std::size_t bytes, cudaStream_t stream) const {
    return bytes <= options_.max_block_bytes
           && (options_.cache_explicit_streams || detail::is_implicit_stream(stream));
  }
  // A block of an implicit stream may be released by another thread, whose per-thread stream is
  // not the one the block was used on. The legacy stream of its device waits for the work of
  // every blocking stream there, so a free ordered on it is safe.
  void give_back(const key& k, void* p, std::size_t bytes) {
    if (k.thread == 0) return upstream_->deallocate(p, bytes, k.stream);
    detail::device_scope scope(k.device);
    upstream_->deallocate(p, bytes, cudaStreamLegacy);
  }
  void* from_upstream(std::size_t bytes, cudaStream_t stream) {
    try {
      return upstream_->allocate(bytes, stream);
    } catch (const error&) {
      if (cache_.cached_bytes() == 0) throw;
    }
    release();
    return upstream_->allocate(bytes, stream);
  }
  void* do_allocate(std::size_t bytes, cudaStream_t stream) override {
    if (bytes == 0) return nullptr;
    if (!cached(bytes, stream)) return from_upstream(bytes, stream);
    const key k = key_of(std::bit_ceil(std::max(bytes, min_block)), stream);
    if (void* p = cache_.take(k)) return p;
    return from_upstream(k.bytes, stream);
  }
  void do_deallocate(void* p, std::size_t bytes, cudaStream_t stream) noexcept override {
    if (p == nullptr) return;
    if (!cached(bytes, stream)) return upstream_->deallocate(p, bytes, stream);
    const key k = key_of(std::bit_ceil(std::max(bytes, min_block)), stream);
    if (!cache_.put(k, p, k.bytes)) upstream_->deallocate(p, k.bytes, stream);
  }

  detail::block_cache<key, detail::stream_block_key_hash> cache_;
  device_memory_resource* upstream_;
  options options_;
};

/// The process-wide default device resource: a `caching_device_resource` (implicit streams) over
/// an `async_memory_resource`. Throws `disc::error` when no usable device or driver exists (so
/// `disc::cuda{}` reports it instead of terminating); the next call tries again. Neither is ever
/// destroyed, so buffers with static storage duration may outlive main safely.
inline device_memory_resource* default_device_resource() {
  struct resources {
    async_memory_resource upstream;
    caching_device_resource cache{&upstream};
  };
  alignas(resources) static unsigned char storage[sizeof(resources)];
  static resources* r = std::construct_at(reinterpret_cast<resources*>(storage));
  return &r->cache;
}
#endif

}  // namespace disc

// Execution policies: the first argument of every bulk operation in disc.
//
// A policy is a small value that says where work runs and where its memory comes from:
//   disc::host{}            the CPU, through Thrust's OpenMP system (any C++20 compiler);
//   disc::host{4}           the same on at most 4 OpenMP threads;
//   disc::cuda{stream}      a CUDA stream and a device memory resource (only under nvcc).
// Containers are parameterised on a memory space instead (disc::host_memory, disc::device_memory);
// a policy may operate on a container when its memory_space matches (see policy_for).
//
// Note: inside namespace disc the name `cuda` is this policy, so disc's own code spells libcu++'s
// namespace `::cuda`.
#pragma once

#include <disc/core/memory_resource.hpp>

#include <concepts>
#include <memory_resource>
#include <type_traits>

namespace disc {

/// Memory the CPU reads and writes (ordinary host memory).
struct host_memory {
  static constexpr const char* name = "host";
};
/// Memory of the current CUDA device.
struct device_memory {
  static constexpr const char* name = "device";
};

/// Runs bulk work on the CPU with OpenMP. `threads == 0` uses OpenMP's default team size.
/// Memory for buffers and for algorithm temporaries comes from `resource` (by default the
/// process-wide caching resource, see default_host_resource).
class host {
 public:
  using memory_space = host_memory;

  host() = default;
  /// Throws `disc::error` when `threads < 0` or `resource` is null.
  explicit host(int threads, std::pmr::memory_resource* resource = default_host_resource())
      : threads_(threads), resource_(resource) {
    require(threads >= 0, "disc::host", "thread count must be >= 0");
    require(resource != nullptr, "disc::host", "memory resource must not be null");
  }

  [[nodiscard]] int threads() const noexcept { return threads_; }
  [[nodiscard]] std::pmr::memory_resource* resource() const noexcept { return resource_; }
  /// Host work is complete when a call returns; provided so generic code can wait on any policy.
  void synchronize() const noexcept {}

 private:
  int threads_ = 0;
  std::pmr::memory_resource* resource_ = default_host_resource();
};

#if DISC_HAS_CUDA
/// Runs bulk work on the current CUDA device, ordered on `stream`; memory for buffers and
/// temporaries comes from `resource`, stream-ordered. Calls return once the work is enqueued,
/// except those that hand a value back to the host (reduce, counts, sizes), which wait for it.
class cuda {
 public:
  using memory_space = device_memory;

  cuda() = default;
  /// Throws `disc::error` when `resource` is null.
  explicit cuda(cudaStream_t stream, device_memory_resource* resource = default_device_resource())
      : stream_(stream), resource_(resource) {
    require(resource != nullptr, "disc::cuda", "memory resource must not be null");
  }

  [[nodiscard]] cudaStream_t stream() const noexcept { return stream_; }
  [[nodiscard]] device_memory_resource* resource() const noexcept { return resource_; }
  /// Blocks until all work enqueued on the stream is done; throws `disc::error` on a CUDA error.
  void synchronize() const {
    check_cuda(cudaStreamSynchronize(stream_), "disc::cuda::synchronize", "cudaStreamSynchronize");
  }

 private:
  // The per-thread default stream keeps threads of a host program from serialising each other.
  cudaStream_t stream_ = cudaStreamPerThread;
  device_memory_resource* resource_ = default_device_resource();
};
#endif

/// True for disc's execution policies (specialise for a policy of your own).
template <class P>
struct is_execution_policy : std::false_type {};
template <>
struct is_execution_policy<host> : std::true_type {};
#if DISC_HAS_CUDA
template <>
struct is_execution_policy<cuda> : std::true_type {};
#endif

/// An execution policy value: `disc::host` or `disc::cuda`.
template <class P>
concept execution_policy = is_execution_policy<std::remove_cvref_t<P>>::value;

/// One of disc's memory spaces.
template <class M>
concept memory_space = std::same_as<M, host_memory> || std::same_as<M, device_memory>;

/// The memory space a policy's work reads and writes.
template <execution_policy P>
using memory_space_t = typename std::remove_cvref_t<P>::memory_space;

/// A policy whose work may touch memory of space `M` (a container's memory space).
template <class P, class M>
concept policy_for = execution_policy<P> && std::same_as<memory_space_t<P>, M>;

/// True for the CUDA policy; lets generic code pick e.g. a device-side copy.
template <class P>
inline constexpr bool is_cuda_policy_v = std::same_as<memory_space_t<P>, device_memory>;

}  // namespace disc

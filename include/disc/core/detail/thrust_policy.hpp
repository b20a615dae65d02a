// Maps a disc policy to the Thrust execution policy that runs it, once, for every primitive.
#pragma once

#include <disc/core/execution.hpp>

#include <thrust/system/omp/execution_policy.h>

#include <cstddef>
#include <exception>
#include <memory_resource>
#include <string_view>
#include <utility>

#include <omp.h>

#if DISC_HAS_CUDA
#include <thrust/system/cuda/execution_policy.h>
#endif

namespace disc::detail {

/// Thrust's temporary storage, taken from the policy's resource so that a failing or pooled
/// resource governs what an algorithm allocates. Exception: Thrust's OpenMP sort allocates
/// per-thread scratch inside its parallel region, where an exception cannot propagate (it would
/// terminate the program); that scratch comes from the global heap instead.
struct host_temporary_allocator {
  using value_type = char;
  std::pmr::memory_resource* resource;

  std::pmr::memory_resource* source() const noexcept {
    return omp_in_parallel() ? std::pmr::new_delete_resource() : resource;
  }
  char* allocate(std::ptrdiff_t n) {
    return static_cast<char*>(
        source()->allocate(static_cast<std::size_t>(n), alignof(std::max_align_t)));
  }
  void deallocate(char* p, std::size_t n) noexcept {
    source()->deallocate(p, n, alignof(std::max_align_t));
  }
};

/// Sets the OpenMP team size for the duration of one call and restores it after.
class omp_thread_scope {
 public:
  explicit omp_thread_scope(int threads) : saved_(threads > 0 ? omp_get_max_threads() : 0) {
    if (threads > 0) omp_set_num_threads(threads);
  }
  omp_thread_scope(const omp_thread_scope&) = delete;
  omp_thread_scope& operator=(const omp_thread_scope&) = delete;
  ~omp_thread_scope() {
    if (saved_ > 0) omp_set_num_threads(saved_);
  }

 private:
  int saved_;
};

/// Runs `f(thrust_policy)` and turns whatever Thrust, the allocator or the runtime throws into a
/// `disc::error` that names `where`.
template <class F>
decltype(auto) rethrow_as_disc_error(std::string_view where, F&& f) {
  try {
    return std::forward<F>(f)();
  } catch (const error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw error(where, "out of memory for algorithm temporaries");
  } catch (const std::exception& e) {
    throw error(where, e.what());
  }
}

template <class F>
decltype(auto) with_thrust(const host& policy, std::string_view where, F&& f) {
  omp_thread_scope scope(policy.threads());
  host_temporary_allocator alloc{policy.resource()};
  return rethrow_as_disc_error(where,
                               [&]() -> decltype(auto) { return f(thrust::omp::par(alloc)); });
}

#if DISC_HAS_CUDA
struct device_temporary_allocator {
  using value_type = char;
  device_memory_resource* resource;
  cudaStream_t stream;
  char* allocate(std::ptrdiff_t n) {
    return static_cast<char*>(resource->allocate(static_cast<std::size_t>(n), stream));
  }
  void deallocate(char* p, std::size_t n) noexcept { resource->deallocate(p, n, stream); }
};

// par_nosync: calls that return no value to the host stay asynchronous on the stream;
// stream-ordered temporaries make that safe.
template <class F>
decltype(auto) with_thrust(const cuda& policy, std::string_view where, F&& f) {
  device_temporary_allocator alloc{policy.resource(), policy.stream()};
  return rethrow_as_disc_error(where, [&]() -> decltype(auto) {
    return f(thrust::cuda::par_nosync(alloc).on(policy.stream()));
  });
}
#endif

}  // namespace disc::detail

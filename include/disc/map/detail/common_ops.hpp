// Functors that several stages of the map share. The map's kernels take named functors, never
// __host__ __device__ lambdas: nvcc keeps such a lambda's host-side call pointer per translation
// unit, and a program whose several .cu files instantiate the same header function may call a
// null pointer on the host backend (docs/gpu-testing.md).
#pragma once

#include <disc/core/config.hpp>
#include <disc/core/view.hpp>

#include <cstdint>

namespace disc::detail {

/// Whether sorted keys[j] starts a run of equal keys (j == 0 or a key unlike the one before).
struct is_run_head {
  view<const std::uint64_t> keys;
  DISC_HD bool operator()(std::uint32_t j) const { return j == 0 || keys[j] != keys[j - 1]; }
};

/// Whether flags[i] is set (nonzero).
template <class T>
struct is_nonzero {
  view<const T> flags;
  DISC_HD bool operator()(std::uint32_t i) const { return flags[i] != 0; }
};

}  // namespace disc::detail

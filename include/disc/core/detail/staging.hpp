// Page-locked host staging for the small values the host reads back from the device (counts,
// sizes, check results). A copy into pageable memory is staged by the driver and returns only
// when it is done; into page-locked memory it is one DMA, so several such copies can be enqueued
// and waited for once (read_each). One block per host thread, made on first use and kept.
#pragma once

#include <disc/core/config.hpp>

#if DISC_HAS_CUDA
#include <disc/core/error.hpp>

#include <cuda_runtime.h>

#include <cstddef>
#include <cstring>
#include <string_view>

namespace disc::detail {

class staging_block {
 public:
  static constexpr std::size_t capacity = 4096;

  /// The calling thread's block. Throws disc::error when page-locked memory is not available.
  static unsigned char* get() {
    thread_local staging_block block;
    return block.data_;
  }

  staging_block(const staging_block&) = delete;
  staging_block& operator=(const staging_block&) = delete;

 private:
  staging_block() {
    check_cuda(cudaMallocHost(reinterpret_cast<void**>(&data_), capacity), "disc::read_each",
               "cudaMallocHost");
  }
  // At thread exit the runtime may already be shut down: nothing to report to.
  ~staging_block() { static_cast<void>(cudaFreeHost(data_)); }

  unsigned char* data_ = nullptr;
};

/// Copies `bytes` (at most staging_block::capacity) of device memory `src` to host `dst` through
/// the calling thread's block: one DMA into page-locked memory and one stream synchronisation,
/// about 2 us less than a copy into pageable memory (bench/core/read_back.cpp).
inline void read_staged(cudaStream_t stream, const void* src, std::size_t bytes, void* dst,
                        std::string_view where) {
  unsigned char* stage = staging_block::get();
  check_cuda(cudaMemcpyAsync(stage, src, bytes, cudaMemcpyDefault, stream), where,
             "cudaMemcpyAsync");
  check_cuda(cudaStreamSynchronize(stream), where, "cudaStreamSynchronize");
  std::memcpy(dst, stage, bytes);
}

}  // namespace disc::detail
#endif

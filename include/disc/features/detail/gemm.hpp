// out = A * B^T for row-major A (m x k, float or half), B (n x k, float) and out (m x n, float):
// Eigen on the host, cuBLAS on CUDA. The only CUDA-specific code of the features module: a GEMM
// is where a vendor library beats anything written once over the bulk primitives.
#pragma once

#include <disc/core/algorithm.hpp>
#include <disc/core/buffer.hpp>
#include <disc/core/error.hpp>
#include <disc/features/half.hpp>

#include <Eigen/Core>

#include <algorithm>
#include <cstddef>
#include <string>
#include <type_traits>
#include <vector>

#if DISC_HAS_CUDA
#include <cublas_v2.h>

#include <unordered_map>
#endif

namespace disc::detail {

using row_major_matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

template <feature_scalar T>
void gemm_abt(const host& policy, view<const T> a, view<const float> b, view<float> out,
              std::size_t m, std::size_t n, std::size_t k) {
  if (m == 0 || n == 0) return;
  using cmap = Eigen::Map<const row_major_matrix>;
  const auto ei = [](std::size_t x) {
    return static_cast<Eigen::Index>(x);
  };
  cmap bm(b.data(), ei(n), ei(k));
  if constexpr (std::is_same_v<T, float>) {
    Eigen::Map<row_major_matrix>(out.data(), ei(m), ei(n)).noalias() =
        cmap(a.data(), ei(m), ei(k)) * bm.transpose();
  } else {
    // Widen half rows block by block, so a large bank never needs a float copy of itself.
    constexpr std::size_t block = 4096;
    std::vector<float> wide(std::min(m, block) * k);
    for (std::size_t r0 = 0; r0 < m; r0 += block) {
      const std::size_t rows = std::min(block, m - r0);
      transform(policy, a.subview(r0 * k, rows * k), view<float>(wide.data(), rows * k),
                convert_feature<float>{});
      Eigen::Map<row_major_matrix>(out.data() + r0 * n, ei(rows), ei(n)).noalias() =
          cmap(wide.data(), ei(rows), ei(k)) * bm.transpose();
    }
  }
}

#if DISC_HAS_CUDA
inline void check_cublas(cublasStatus_t status, std::string_view where, std::string_view call) {
  if (status == CUBLAS_STATUS_SUCCESS) return;
  throw error(where, std::string(call) + " failed: " + cublasGetStatusName(status) + " ("
                         + cublasGetStatusString(status) + ")");
}

/// One cuBLAS handle per host thread and device, created on first use (cublasCreate costs
/// milliseconds, far more than a frame's GEMM).
inline cublasHandle_t cublas_handle(std::string_view where) {
  struct handles {
    std::unordered_map<int, cublasHandle_t> by_device;
    ~handles() {
      for (auto& [device, h] : by_device)
        (void)cublasDestroy(h);  // at thread exit nothing can be reported
    }
  };
  thread_local handles cache;
  int device = 0;
  check_cuda(cudaGetDevice(&device), where, "cudaGetDevice");
  auto it = cache.by_device.find(device);
  if (it != cache.by_device.end()) return it->second;
  cublasHandle_t h = nullptr;
  check_cublas(cublasCreate(&h), where, "cublasCreate");
  cache.by_device.emplace(device, h);
  return h;
}

template <feature_scalar T>
void gemm_abt(const cuda& policy, view<const T> a, view<const float> b, view<float> out,
              std::size_t m, std::size_t n, std::size_t k) {
  constexpr const char* where = "disc::cosine_scores";
  if (m == 0 || n == 0) return;
  cublasHandle_t h = cublas_handle(where);
  check_cublas(cublasSetStream(h, policy.stream()), where, "cublasSetStream");
  const float one = 1.0f, zero = 0.0f;
  const auto ci = [](std::size_t x) {
    return static_cast<int>(x);
  };
  // Row-major out (m x n) is column-major out^T (n x m) = B_cm^T * A_cm, where A_cm (k x m) and
  // B_cm (k x n) are the row-major inputs read column-major.
  if constexpr (std::is_same_v<T, float>) {
    check_cublas(cublasSgemm(h, CUBLAS_OP_T, CUBLAS_OP_N, ci(n), ci(m), ci(k), &one, b.data(),
                             ci(k), a.data(), ci(k), &zero, out.data(), ci(n)),
                 where, "cublasSgemm");
  } else {
    // Tensor-core GEMM in half x half with float accumulation: the (small) text side is rounded
    // to half; a float copy of a large bank would cost more memory than the bank itself.
    buffer<half, device_memory> bh(policy, b.size());
    transform(policy, b, bh, convert_feature<half>{});
    check_cublas(cublasGemmEx(h, CUBLAS_OP_T, CUBLAS_OP_N, ci(n), ci(m), ci(k), &one, bh.data(),
                              CUDA_R_16F, ci(k), a.data(), CUDA_R_16F, ci(k), &zero, out.data(),
                              CUDA_R_32F, ci(n), CUBLAS_COMPUTE_32F, CUBLAS_GEMM_DEFAULT),
                 where, "cublasGemmEx");
  }
}
#endif

}  // namespace disc::detail

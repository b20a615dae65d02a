// Backend choice shared by the examples: what `--backend host|cuda|auto` resolves to in this
// build, and running a body with the matching execution policy.
#pragma once

#include <disc/core.hpp>

#include <string>

#if DISC_HAS_CUDA
#include <cuda_runtime.h>
#endif

namespace disc_examples {

/// The backend `asked` means here: "auto" is cuda in a CUDA build with a visible device, else
/// host. Throws disc::error (naming `program`) for cuda in a host-only build or without a usable
/// device, so that disc::cuda{} never reaches a default resource that cannot start.
inline std::string resolve_backend(const char* program, const std::string& asked) {
  if (asked == "cuda" && !DISC_HAS_CUDA)
    throw disc::error(program, "--backend cuda needs a CUDA build (this one is host-only)");
#if DISC_HAS_CUDA
  int devices = 0;
  const cudaError_t status = cudaGetDeviceCount(&devices);
  const bool usable = status == cudaSuccess && devices > 0;
  if (!usable) cudaGetLastError();  // clear the "no device" error for later calls
  if (asked == "cuda" && !usable)
    throw disc::error(
        program, std::string("--backend cuda: no usable CUDA device (")
                     + (status == cudaSuccess ? "none found" : cudaGetErrorString(status)) + ")");
  if (asked == "auto") return usable ? "cuda" : "host";
#endif
  return asked == "auto" ? "host" : asked;
}

/// body(disc::cuda{}) for a resolved "cuda" backend, else body(disc::host{}).
template <class F>
int with_policy(const std::string& backend, F&& body) {
#if DISC_HAS_CUDA
  if (backend == "cuda") return body(disc::cuda{});
#endif
  (void)backend;
  return body(disc::host{});
}

}  // namespace disc_examples

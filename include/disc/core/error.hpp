// disc::error and the checks that produce it.
#pragma once

#include <disc/core/config.hpp>

#include <stdexcept>
#include <string>
#include <string_view>

#if DISC_HAS_CUDA
#include <cuda_runtime_api.h>
#endif

namespace disc {

/// The one exception type disc throws. Its message starts with the public call that failed
/// ("disc::sort: ...") and says what was wrong, so a log line alone identifies the problem.
class error : public std::runtime_error {
 public:
  /// `where` names the call (e.g. "disc::hash_map::insert"), `what` the problem.
  error(std::string_view where, std::string_view what)
      : std::runtime_error(std::string(where) + ": " + std::string(what)) {}
};

/// Throws `disc::error(where, what)` unless `condition` holds. For argument checks at public
/// entry points; `what` is only materialised on failure.
inline void require(bool condition, std::string_view where, std::string_view what) {
  if (!condition) throw error(where, what);
}

/// Tag of the bulk calls that skip their passes over the data (non-finite values, indices out of
/// range): for callers that have already established what those passes check, such as
/// disc::mapper for the rows it derives from checked inputs. Size checks still run: they cost no
/// pass. On CUDA each skipped pass is a stream synchronisation.
struct unchecked_t {
  explicit unchecked_t() = default;
};
inline constexpr unchecked_t unchecked{};

#if DISC_HAS_CUDA
/// Converts a CUDA runtime status into a `disc::error` naming the call and the CUDA error.
inline void check_cuda(cudaError_t status, std::string_view where, std::string_view call) {
  if (status == cudaSuccess) return;
  // Clear the sticky last-error slot so one failure is not re-reported by the next check.
  (void)cudaGetLastError();
  throw error(where, std::string(call) + " failed: " + cudaGetErrorName(status) + " ("
                         + cudaGetErrorString(status) + ")");
}
#endif

}  // namespace disc

// Shared helpers for disc's tests: the policies a binary runs, seeded data and host/device moves.
//
// Test sources are compiled twice: by g++ into the host test binaries, and by nvcc (several
// sources of one module in a single translation unit) into the `cuda`-labelled binaries, where
// DISC_TEST_POLICIES holds both backends. Helpers of a test file therefore live in a namespace
// named after the file.
#pragma once

#include <disc/core.hpp>

#include <catch2/catch.hpp>

#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#if DISC_HAS_CUDA
#define DISC_TEST_POLICIES disc::host, disc::cuda
#else
#define DISC_TEST_POLICIES disc::host
#endif

namespace disc_test {

/// The default-constructed policy of type P (disc::host{} or disc::cuda{}).
template <class P>
P make_policy() {
  return P{};
}

/// `n` uniformly distributed integers in [lo, hi] from a fixed seed.
template <class T>
std::vector<T> random_integers(std::size_t n, std::uint64_t seed, T lo, T hi) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<T> dist(lo, hi);
  std::vector<T> out(n);
  for (auto& x : out)
    x = dist(rng);
  return out;
}

/// The sizes every primitive is checked on: empty, one, around powers of two, and a large one.
inline std::vector<std::size_t> adversarial_sizes() {
  return {0, 1, 2, 3, 31, 32, 33, 1023, 1024, 1025, 65535, 65537, (1u << 20) + 1};
}

/// A copy of host data in the policy's memory space (device memory for disc::cuda).
template <class P, class T>
auto on(const P& policy, const std::vector<T>& v) {
  return disc::to_buffer(policy, v);
}

/// Runs `f` and checks that it throws a disc::error whose message contains `fragment`.
template <class F>
void require_disc_error(F&& f, const std::string& fragment) {
  try {
    f();
  } catch (const disc::error& e) {
    INFO("message: " << e.what());
    REQUIRE(std::string(e.what()).find(fragment) != std::string::npos);
    return;
  }
  FAIL("expected a disc::error containing '" << fragment << "'");
}

/// A fresh folder under the system's temp directory, named by `prefix` and a random number,
/// removed with everything in it at scope exit.
struct temp_dir {
  std::filesystem::path path;
  explicit temp_dir(const std::string& prefix = "disc_test_") {
    static std::mt19937_64 rng{std::random_device{}()};
    path = std::filesystem::temp_directory_path() / (prefix + std::to_string(rng()));
    std::filesystem::create_directories(path);
  }
  ~temp_dir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  temp_dir(const temp_dir&) = delete;
  temp_dir& operator=(const temp_dir&) = delete;
  /// The path of `name` inside the folder, as a string.
  [[nodiscard]] std::string operator/(const std::string& name) const {
    return (path / name).string();
  }
};

}  // namespace disc_test

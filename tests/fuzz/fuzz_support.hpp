// Shared helpers of disc's libFuzzer targets (tests/fuzz/*.cpp, built with -DDISC_BUILD_FUZZERS=ON
// by clang, see scripts/fuzz.sh and docs/reliability.md).
//
// The rule every target checks: a reader or integrate given any bytes either succeeds or throws
// disc::error. Any other exception, a crash or a sanitizer report is a finding; so is a broken
// round trip or invariant, reported through fuzz_fail (which aborts, so libFuzzer saves the input).
#pragma once

#include <disc/core/error.hpp>

#include <unistd.h>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <typeinfo>
#include <vector>

namespace disc_fuzz {

/// Reports a finding and aborts (libFuzzer then writes the input to crash-*).
[[noreturn]] inline void fuzz_fail(const std::string& what) {
  std::fprintf(stderr, "disc fuzz finding: %s\n", what.c_str());
  std::fflush(stderr);
  std::abort();
}

/// Runs f(); a disc::error is an accepted outcome (returns false), success returns true, and any
/// other exception is a finding.
template <class F>
bool accepts(F&& f) {
  try {
    f();
    return true;
  } catch (const disc::error&) {
    return false;
  } catch (const std::exception& e) {
    fuzz_fail(std::string("exception other than disc::error (") + typeid(e).name()
              + "): " + e.what());
  } catch (...) {
    fuzz_fail("exception of a type not derived from std::exception");
  }
}

/// A folder of this process under the temp directory (TMPDIR; scripts/fuzz.sh points it at
/// /dev/shm), removed at exit.
inline const std::filesystem::path& scratch() {
  struct holder {
    std::filesystem::path path;
    holder() {
      path = std::filesystem::temp_directory_path()
             / ("disc_fuzz_" + std::to_string(static_cast<long long>(::getpid())));
      std::filesystem::create_directories(path);
    }
    ~holder() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static holder h;
  return h.path;
}

/// Writes `bytes` to `file` (creating its folder), replacing it.
inline void write_file(const std::filesystem::path& file, std::string_view bytes) {
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) fuzz_fail("cannot write the scratch file " + file.string());
}

/// The whole content of `file`.
inline std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

/// Separates the files of a multi-file input (the dataset and inference targets); the seed
/// corpora and tests/fuzz/disc.dict use it.
inline constexpr std::string_view part_separator = "\n--disc-part--\n";

/// Splits `data` at part_separator (at most `max_parts` parts; the last keeps the rest).
inline std::vector<std::string_view> split_parts(std::string_view data, std::size_t max_parts) {
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const std::size_t at = data.find(part_separator);
    if (at == std::string_view::npos) break;
    parts.push_back(data.substr(0, at));
    data.remove_prefix(at + part_separator.size());
  }
  parts.push_back(data);
  return parts;
}

/// Byte-wise equality of two trivially copyable vectors (NaN payloads included).
template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size()
         && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

}  // namespace disc_fuzz

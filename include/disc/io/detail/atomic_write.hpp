// Writing a file so that a failure never destroys the previous one: the bytes go to `path.tmp`,
// which is renamed over `path` only once it is complete.
#pragma once

#include <disc/core/error.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

namespace disc::io::detail {

/// Calls write(std::ofstream&) on `path.tmp`, then renames it over `path`. Throws disc::error
/// (from `where`) for a failed open, write or rename; the temporary is removed on failure.
template <class Write>
void write_atomically(const std::filesystem::path& path, const char* where, Write write) {
  std::filesystem::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    require(static_cast<bool>(out), where, tmp.string() + ": cannot be opened for writing");
    write(out);
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw error(where, tmp.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string reason = ec.message();
    std::filesystem::remove(tmp, ec);
    throw error(where, path.string() + ": cannot rename " + tmp.string() + " over it: " + reason);
  }
}

}  // namespace disc::io::detail

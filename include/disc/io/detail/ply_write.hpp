// Internals of write_ply: the header and the interleaved binary rows, written atomically.
#pragma once

#include <disc/core/vec.hpp>
#include <disc/io/detail/atomic_write.hpp>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

namespace disc::io::detail {

/// The PLY type name and byte size of a column's value type.
template <class T>
constexpr const char* ply_type_name() {
  if constexpr (std::is_same_v<T, float>) return "float";
  if constexpr (std::is_same_v<T, std::int32_t>) return "int";
  if constexpr (std::is_same_v<T, std::uint32_t>) return "uint";
}

/// Writes `rows` interleaved rows (point, then one value per column) to `out` in chunks.
template <class Column>
void write_ply_rows(std::ofstream& out, std::span<const vec3f> points,
                    const std::vector<Column>& columns) {
  const std::size_t row_bytes = 12 + 4 * columns.size();  // every column type is 4 bytes wide
  constexpr std::size_t chunk_rows = 1 << 14;
  std::vector<char> chunk(chunk_rows * row_bytes);
  for (std::size_t first = 0; first < points.size(); first += chunk_rows) {
    const std::size_t n = std::min(chunk_rows, points.size() - first);
    char* p = chunk.data();
    for (std::size_t i = first; i < first + n; ++i) {
      const float xyz[3] = {points[i].x, points[i].y, points[i].z};
      std::memcpy(p, xyz, sizeof xyz);
      p += sizeof xyz;
      for (const Column& c : columns) {
        std::visit([&](const auto& values) { std::memcpy(p, &values[i], 4); }, c.values);
        p += 4;
      }
    }
    out.write(chunk.data(), static_cast<std::streamsize>(p - chunk.data()));
  }
}

/// Writes header and rows to `path` through write_atomically (a failure leaves `path` as it was).
template <class Column>
void write_ply_file(const std::filesystem::path& path, std::span<const vec3f> points,
                    const std::vector<Column>& columns) {
  write_atomically(path, "disc::io::write_ply", [&](std::ofstream& out) {
    out << "ply\nformat binary_little_endian 1.0\ncomment written by disc\nelement vertex "
        << points.size() << "\nproperty float x\nproperty float y\nproperty float z\n";
    for (const Column& c : columns) {
      const char* type = std::visit(
          [](const auto& v) {
            return ply_type_name<typename std::decay_t<decltype(v)>::value_type>();
          },
          c.values);
      out << "property " << type << ' ' << c.name << '\n';
    }
    out << "end_header\n";
    write_ply_rows(out, points, columns);
  });
}

}  // namespace disc::io::detail

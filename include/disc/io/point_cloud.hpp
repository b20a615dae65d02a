// disc::io::point_cloud: reading PLY and text point files, and writing binary PLY.
//
// Host-side only: the readers return std::vectors; move the points to a device with
// disc::to_buffer. All errors are disc::error naming the call, the file and the problem.
#pragma once

#include <disc/io/detail/ply_read.hpp>
#include <disc/io/detail/ply_write.hpp>
#include <disc/io/detail/xyz_read.hpp>

#include <cctype>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace disc::io {

/// One extra per-point property of a read cloud (a PLY vertex property other than x, y, z),
/// converted to float whatever its type in the file.
struct point_property {
  std::string name;
  std::vector<float> values;  ///< one value per point
};

/// Points read from a file, with any extra scalar PLY vertex properties (normals, colours, ...).
struct point_cloud {
  std::vector<vec3f> points;
  std::vector<point_property> properties;  ///< in file order; empty for text files

  /// The values of the property `name`, or nullptr if the file had none.
  [[nodiscard]] const std::vector<float>* property(std::string_view name) const {
    for (const point_property& p : properties)
      if (p.name == name) return &p.values;
    return nullptr;
  }
};

namespace detail {

/// The cloud of a PLY file already held in `data`.
inline point_cloud read_ply(std::string_view data, const source& src) {
  ply_vertices v = read_ply_data(data, src);
  point_cloud cloud{std::move(v.points), {}};
  for (std::size_t i = 0; i < v.names.size(); ++i) {
    cloud.properties.push_back({std::move(v.names[i]), std::move(v.columns[i])});
  }
  return cloud;
}

/// True when `data` starts with the PLY magic line ("ply\n" or "ply\r\n").
inline bool has_ply_magic(std::string_view data) {
  return data.starts_with("ply\n") || data.starts_with("ply\r\n");
}

/// The lower-case extension of `file`, with its dot (".ply").
inline std::string lower_extension(const std::filesystem::path& file) {
  std::string ext = file.extension().string();
  for (char& c : ext)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

}  // namespace detail

/// Reads a PLY file: ascii or binary_little_endian (binary_big_endian is rejected), with
/// properties of any scalar type and spelling (char ... double, int8 ... float64), x, y, z of any
/// type at any position, the vertex element anywhere among others (faces with list properties are
/// skipped), comment/obj_info lines and "\r\n" line ends. Non-finite values are kept as read.
/// Throws disc::error for a missing file, a bad header, missing x/y/z, malformed numbers or data
/// shorter than the header declares.
inline point_cloud read_ply(const std::filesystem::path& file) {
  const detail::source src{"disc::io::read_ply", file};
  return detail::read_ply(detail::read_file(src), src);
}

/// Reads a text point file: one point a line, at least three numbers (x y z) separated by blanks,
/// tabs or commas, further columns (normals, colours) ignored; blank lines and '#' comments are
/// skipped, and so is a first line holding a single integer (the point count of .pts files).
/// Throws disc::error naming the line for a line with fewer than three numbers or a malformed one.
inline point_cloud read_xyz(const std::filesystem::path& file) {
  const detail::source src{"disc::io::read_xyz", file};
  return {detail::read_xyz_data(detail::read_file(src), src), {}};
}

/// Reads a point file of either kind: PLY when it starts with the "ply" magic line, else text for
/// the extensions .xyz, .txt and .pts (any case). Throws disc::error for any other file, and as
/// read_ply / read_xyz.
inline point_cloud read_point_cloud(const std::filesystem::path& file) {
  const detail::source src{"disc::io::read_point_cloud", file};
  const std::string data = detail::read_file(src);
  const std::string ext = detail::lower_extension(file);
  if (detail::has_ply_magic(data)) return detail::read_ply(data, src);
  if (ext == ".ply") src.fail("not a PLY file (no 'ply' magic line)");
  if (ext == ".xyz" || ext == ".txt" || ext == ".pts") {
    return {detail::read_xyz_data(data, src), {}};
  }
  src.fail("unknown point file format '" + ext + "' (expected .ply, .xyz, .txt or .pts)");
}

/// One per-point column for write_ply: a name and a non-owning span of float, int32 ("int") or
/// uint32 ("uint") values, one per point. The span must outlive the write_ply call.
struct ply_column {
  using values_type = std::variant<std::span<const float>, std::span<const std::int32_t>,
                                   std::span<const std::uint32_t>>;
  std::string name;
  values_type values;

  ply_column(std::string column_name, std::span<const float> v)
      : name(std::move(column_name)), values(v) {}
  ply_column(std::string column_name, std::span<const std::int32_t> v)
      : name(std::move(column_name)), values(v) {}
  ply_column(std::string column_name, std::span<const std::uint32_t> v)
      : name(std::move(column_name)), values(v) {}

  /// Number of values.
  [[nodiscard]] std::size_t size() const {
    return std::visit([](const auto& v) { return v.size(); }, values);
  }
};

/// Writes `points` (float x, y, z) and `columns` as a binary_little_endian PLY. The file is first
/// written to "<file>.tmp" and then renamed over `file`, so an interrupted write never destroys a
/// previous file. Throws disc::error for a column whose size differs from the point count, a
/// column name that is empty, holds blanks, repeats or is x/y/z, or a failed write.
inline void write_ply(const std::filesystem::path& file, std::span<const vec3f> points,
                      const std::vector<ply_column>& columns = {}) {
  constexpr const char* where = "disc::io::write_ply";
  const std::string prefix = file.string() + ": column '";
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const ply_column& c = columns[i];
    const bool blank = std::ranges::any_of(
        c.name, [](char ch) { return std::isspace(static_cast<unsigned char>(ch)) != 0; });
    require(!c.name.empty() && !blank, where, prefix + c.name + "' is not a valid PLY name");
    require(c.name != "x" && c.name != "y" && c.name != "z", where,
            prefix + c.name + "' clashes with the coordinates");
    for (std::size_t j = 0; j < i; ++j)
      require(columns[j].name != c.name, where, prefix + c.name + "' appears twice");
    require(c.size() == points.size(), where,
            prefix + c.name + "' has " + std::to_string(c.size()) + " values but there are "
                + std::to_string(points.size()) + " points");
  }
  detail::write_ply_file(file, points, columns);
}

}  // namespace disc::io

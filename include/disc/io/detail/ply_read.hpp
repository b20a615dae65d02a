// Internals of the PLY reader: the vertex element of an ascii or binary_little_endian body.
#pragma once

#include <disc/core/vec.hpp>
#include <disc/io/detail/ply_header.hpp>

#include <algorithm>
#include <bit>
#include <cstring>
#include <optional>

namespace disc::io::detail {

static_assert(std::endian::native == std::endian::little,
              "disc::io reads and writes little-endian PLY on little-endian hosts only");

/// What the reader keeps of the vertex element: positions and every other scalar property.
struct ply_vertices {
  std::vector<vec3f> points;
  std::vector<std::string> names;           ///< the extra scalar properties, in file order
  std::vector<std::vector<float>> columns;  ///< their values, one vector per name
};

/// The value of `type` stored at `p` (little-endian), widened to double.
inline double load_value(ply_type type, const char* p) {
  const auto load = [p]<class T>(T) {
    T v;
    std::memcpy(&v, p, sizeof v);
    return static_cast<double>(v);
  };
  switch (type) {
    case ply_type::int8:
      return load(std::int8_t{});
    case ply_type::uint8:
      return load(std::uint8_t{});
    case ply_type::int16:
      return load(std::int16_t{});
    case ply_type::uint16:
      return load(std::uint16_t{});
    case ply_type::int32:
      return load(std::int32_t{});
    case ply_type::uint32:
      return load(std::uint32_t{});
    case ply_type::float32:
      return load(float{});
    case ply_type::float64:
      return load(double{});
  }
  return 0;
}

/// As load_value, read straight into float when the file holds floats (no double rounding).
inline float load_float(ply_type type, const char* p) {
  if (type != ply_type::float32) return static_cast<float>(load_value(type, p));
  float v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

/// Where the reader finds x, y, z and the extra columns among the vertex element's properties.
struct vertex_layout {
  std::size_t element = 0;
  std::array<std::size_t, 3> xyz{};
  std::vector<std::size_t> extra;
};

/// Finds the vertex element and its x, y, z properties (scalars of any type, anywhere).
inline vertex_layout find_vertex_layout(const ply_header& h, const source& src) {
  vertex_layout layout;
  const auto is_vertex = [](const ply_element& e) {
    return e.name == "vertex";
  };
  const auto it = std::find_if(h.elements.begin(), h.elements.end(), is_vertex);
  if (it == h.elements.end()) src.fail("PLY header declares no vertex element");
  layout.element = static_cast<std::size_t>(it - h.elements.begin());
  std::array<bool, 3> found{};
  for (std::size_t i = 0; i < it->properties.size(); ++i) {
    const ply_property& p = it->properties[i];
    const int axis = p.name == "x" ? 0 : p.name == "y" ? 1 : p.name == "z" ? 2 : -1;
    if (p.is_list) {
      if (axis >= 0) src.fail("vertex property '" + p.name + "' is a list, expected a scalar");
    } else if (axis >= 0) {
      // A second x (y, z) would leave the first neither a coordinate nor an extra column.
      if (found[static_cast<std::size_t>(axis)]) {
        src.fail("vertex element declares property '" + p.name + "' twice");
      }
      layout.xyz[static_cast<std::size_t>(axis)] = i;
      found[static_cast<std::size_t>(axis)] = true;
    } else {
      layout.extra.push_back(i);
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (!found[static_cast<std::size_t>(a)]) {
      src.fail(std::string("vertex element has no '") + "xyz"[a] + "' property");
    }
  }
  return layout;
}

/// "header declares N vertices but the file ends after K" (or "N 'face' elements").
inline std::string truncated(const ply_element& e, std::uint64_t rows) {
  const std::string what = e.name == "vertex" ? " vertices" : " '" + e.name + "' elements";
  return "header declares " + std::to_string(e.count) + what + " but the file ends after "
         + std::to_string(rows);
}

/// An empty result sized for up to `rows` vertices of `e`, with the extra columns named.
inline ply_vertices make_vertices(const ply_element& e, const vertex_layout& layout,
                                  std::uint64_t rows) {
  ply_vertices v;
  v.points.reserve(static_cast<std::size_t>(rows));
  for (std::size_t i : layout.extra) {
    v.names.push_back(e.properties[i].name);
    v.columns.emplace_back().reserve(static_cast<std::size_t>(rows));
  }
  return v;
}

/// Byte offsets of each property in the binary row at `pos`, and the row's end; nullopt if the
/// row runs past the data. Throws for a negative list length.
inline std::optional<std::size_t> walk_row(std::string_view data, std::size_t pos,
                                           const ply_element& e, std::vector<std::size_t>& offs,
                                           const source& src) {
  offs.clear();
  for (const ply_property& p : e.properties) {
    if (p.is_list) {
      if (data.size() - pos < size_of(p.count_type)) return std::nullopt;
      const double n = load_value(p.count_type, data.data() + pos);
      if (n < 0) src.fail("negative list length in element '" + e.name + "'");
      pos += size_of(p.count_type);
      offs.push_back(pos);
      const auto bytes = static_cast<std::uint64_t>(n) * size_of(p.type);
      if (data.size() - pos < bytes) return std::nullopt;
      pos += static_cast<std::size_t>(bytes);
    } else {
      if (data.size() - pos < size_of(p.type)) return std::nullopt;
      offs.push_back(pos);
      pos += size_of(p.type);
    }
  }
  return pos;
}

/// Reads (`out` set) or skips (`out` null) the rows of `e` in a binary body from `pos`.
inline void read_binary_element(std::string_view data, std::size_t& pos, const ply_element& e,
                                const vertex_layout& layout, ply_vertices* out, const source& src) {
  std::vector<std::size_t> offs;
  const bool fixed = e.fixed_size();
  const std::size_t stride = e.row_bytes();
  if (fixed && stride > 0 && (data.size() - pos) / stride < e.count) {
    src.fail(truncated(e, (data.size() - pos) / stride));
  }
  if (fixed && out == nullptr) {
    pos += static_cast<std::size_t>(e.count * stride);
    return;
  }
  if (fixed) {
    std::size_t offset = 0;
    for (const ply_property& p : e.properties) {
      offs.push_back(offset);
      offset += size_of(p.type);
    }
  }
  for (std::uint64_t row = 0; row < e.count; ++row) {
    std::size_t base = 0;
    if (fixed) {
      base = pos;
      pos += stride;
    } else {
      const std::optional<std::size_t> end = walk_row(data, pos, e, offs, src);
      if (!end) src.fail(truncated(e, row));
      pos = *end;
    }
    if (out == nullptr) continue;
    const char* d = data.data() + base;
    const auto value = [&](std::size_t i) {
      return load_float(e.properties[i].type, d + offs[i]);
    };
    out->points.push_back({value(layout.xyz[0]), value(layout.xyz[1]), value(layout.xyz[2])});
    for (std::size_t c = 0; c < layout.extra.size(); ++c) {
      out->columns[c].push_back(value(layout.extra[c]));
    }
  }
}

/// Parses the ascii vertex row `line` (file line `number`) into `out`.
inline void read_ascii_vertex(std::string_view line, std::size_t number, const ply_element& e,
                              const vertex_layout& layout, ply_vertices& out, const source& src) {
  std::size_t at = 0;
  vec3f point;
  std::size_t extra = 0;
  for (std::size_t i = 0; i < e.properties.size(); ++i) {
    const ply_property& p = e.properties[i];
    std::string_view token = next_token(line, at);
    if (token.empty()) src.fail_line(number, "too few values for property '" + p.name + "'");
    if (p.is_list) {
      std::uint64_t n = 0;
      if (!parse_number(token, n)) src.fail_line(number, "bad list length " + not_a_number(token));
      for (std::uint64_t k = 0; k < n; ++k)
        if (next_token(line, at).empty()) src.fail_line(number, "list '" + p.name + "' too short");
      continue;
    }
    const int axis = i == layout.xyz[0] ? 0 : i == layout.xyz[1] ? 1 : i == layout.xyz[2] ? 2 : -1;
    if (axis >= 0) {
      if (!parse_number(token, point[axis])) src.fail_line(number, not_a_number(token));
    } else {
      double value = 0;
      if (!parse_number(token, value)) src.fail_line(number, not_a_number(token));
      out.columns[extra++].push_back(static_cast<float>(value));
    }
  }
  if (!next_token(line, at).empty()) src.fail_line(number, "more values than the header declares");
  out.points.push_back(point);
}

/// Reads the vertex element of an ascii body: one row per non-blank line; rows of earlier
/// elements are skipped line by line.
inline ply_vertices read_ascii_body(std::string_view data, const ply_header& h,
                                    const vertex_layout& layout, const source& src) {
  std::size_t pos = h.body_offset, number = h.body_line - 1;
  std::string_view line;
  const auto next_row = [&] {
    while (next_line(data, pos, line)) {
      ++number;
      std::size_t at = 0;
      if (!next_token(line, at).empty()) return true;
    }
    return false;
  };
  for (std::size_t i = 0; i < layout.element; ++i) {
    const ply_element& e = h.elements[i];
    for (std::uint64_t row = 0; row < e.count; ++row)
      if (!next_row()) src.fail(truncated(e, row));
  }
  const ply_element& v = h.elements[layout.element];
  ply_vertices out = make_vertices(v, layout, std::min<std::uint64_t>(v.count, data.size() / 2));
  for (std::uint64_t row = 0; row < v.count; ++row) {
    if (!next_row()) src.fail(truncated(v, row));
    read_ascii_vertex(line, number, v, layout, out, src);
  }
  return out;
}

/// Reads the vertex element of a PLY file held in `data`.
inline ply_vertices read_ply_data(std::string_view data, const source& src) {
  const ply_header h = parse_ply_header(data, src);
  const vertex_layout layout = find_vertex_layout(h, src);
  if (h.format == ply_format::ascii) return read_ascii_body(data, h, layout, src);
  std::size_t pos = h.body_offset;
  for (std::size_t i = 0; i < layout.element; ++i) {
    read_binary_element(data, pos, h.elements[i], layout, nullptr, src);
  }
  const ply_element& v = h.elements[layout.element];
  const std::size_t min_row = std::max<std::size_t>(v.row_bytes(), 1);
  ply_vertices out =
      make_vertices(v, layout, std::min<std::uint64_t>(v.count, data.size() / min_row));
  read_binary_element(data, pos, v, layout, &out, src);
  return out;
}

}  // namespace disc::io::detail

// disc::io NPY files: read and write NumPy's .npy arrays (versions 1.0 and 2.0, C order,
// little-endian float32, float16, int32 and uint8, any rank), the format the evaluation tools
// exchange labels, features and point clouds in.
#pragma once

#include <disc/features/half.hpp>
#include <disc/io/detail/atomic_write.hpp>
#include <disc/io/detail/npy_header.hpp>

#include <concepts>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

namespace disc::io {

/// The C++ types of the NPY dtypes: float (float32), disc::half (float16), std::int32_t, uint8_t.
template <class T>
concept npy_scalar = std::same_as<T, float> || std::same_as<T, half> || std::same_as<
    T, std::int32_t> || std::same_as<T, std::uint8_t>;

/// The dtype of T.
template <npy_scalar T>
constexpr npy_dtype npy_dtype_of() {
  if constexpr (std::same_as<T, float>) return npy_dtype::float32;
  if constexpr (std::same_as<T, half>) return npy_dtype::float16;
  if constexpr (std::same_as<T, std::int32_t>) return npy_dtype::int32;
  if constexpr (std::same_as<T, std::uint8_t>) return npy_dtype::uint8;
}

/// The name of a dtype ("float32", "float16", "int32", "uint8").
constexpr const char* to_string(npy_dtype t) {
  switch (t) {
    case npy_dtype::float32:
      return "float32";
    case npy_dtype::float16:
      return "float16";
    case npy_dtype::int32:
      return "int32";
    case npy_dtype::uint8:
      return "uint8";
  }
  return "?";
}

/// An array as stored in an NPY file: its dtype, shape (empty for a scalar) and the raw
/// little-endian element bytes in C order.
struct npy_array {
  npy_dtype dtype = npy_dtype::float32;
  std::vector<std::size_t> shape;
  std::vector<std::byte> bytes;

  /// The number of elements (the product of the shape; 1 for rank 0).
  [[nodiscard]] std::size_t size() const noexcept {
    std::size_t n = 1;
    for (std::size_t d : shape)
      n *= d;
    return n;
  }
  /// The elements as T. Throws `disc::error` ("disc::io::npy_array::values: ...") when T is not
  /// the array's dtype or the byte count is not size() elements.
  template <npy_scalar T>
  [[nodiscard]] std::span<const T> values() const {
    check<T>("disc::io::npy_array::values");
    return {reinterpret_cast<const T*>(bytes.data()), size()};
  }
  template <npy_scalar T>
  [[nodiscard]] std::span<T> values() {
    check<T>("disc::io::npy_array::values");
    return {reinterpret_cast<T*>(bytes.data()), size()};
  }

  /// An array of `shape` holding a copy of `data` (data.size() must equal the shape's product).
  template <npy_scalar T>
  static npy_array of(std::span<const T> data, std::vector<std::size_t> shape) {
    npy_array a{npy_dtype_of<T>(), std::move(shape), {}};
    require(a.size() == data.size(), "disc::io::npy_array::of",
            std::to_string(data.size()) + " values for the shape " + detail::npy_shape_text(a.shape)
                + " of " + std::to_string(a.size()) + " elements");
    a.bytes.resize(data.size_bytes());
    if (!data.empty()) std::memcpy(a.bytes.data(), data.data(), data.size_bytes());
    return a;
  }

 private:
  template <class T>
  void check(const char* where) const {
    require(dtype == npy_dtype_of<T>(), where,
            std::string("the array holds ") + to_string(dtype) + ", not "
                + to_string(npy_dtype_of<T>()));
    require(bytes.size() == size() * sizeof(T), where,
            std::to_string(bytes.size()) + " bytes for " + std::to_string(size()) + " elements");
  }
};

/// Reads an NPY file. Versions 1.0 and 2.0; dtypes '<f4', '<f2', '<i4', '|u1' (and '<u1',
/// '=' for little-endian); C order; any rank, 0 included. Throws `disc::error`
/// ("disc::io::read_npy: <file>: <problem>") for a missing file, a bad magic, a version other
/// than 1.0/2.0, a malformed or truncated header, fortran_order True, an unsupported dtype, a
/// big-endian dtype, and data that is shorter ("truncated") or longer than the shape says.
inline npy_array read_npy(const std::filesystem::path& file) {
  const detail::source src{"disc::io::read_npy", file};
  const std::string data = detail::read_file(src);
  if (data.size() < 6 || data.compare(0, 6, "\x93NUMPY") != 0) {
    src.fail("bad magic: not an NPY file");
  }
  if (data.size() < 10) src.fail("truncated header");
  const auto major = static_cast<unsigned char>(data[6]);
  const auto minor = static_cast<unsigned char>(data[7]);
  if ((major != 1 && major != 2) || minor != 0) {
    src.fail("unsupported NPY version " + std::to_string(major) + "." + std::to_string(minor)
             + " (1.0 and 2.0 are read)");
  }
  const std::size_t len_bytes = major == 1 ? 2 : 4;
  if (data.size() < 8 + len_bytes) src.fail("truncated header");
  std::size_t header_len = 0;
  for (std::size_t b = 0; b < len_bytes; ++b)
    header_len |= std::size_t{static_cast<unsigned char>(data[8 + b])} << (8 * b);
  const std::size_t start = 8 + len_bytes;
  if (data.size() - start < header_len) {
    src.fail("truncated header: it declares " + std::to_string(header_len)
             + " bytes but the file ends after " + std::to_string(data.size() - start));
  }
  const std::string_view dict(data.data() + start, header_len);
  const detail::npy_header h = detail::npy_dict_parser(src, dict).parse();
  const std::size_t item = npy_itemsize(h.dtype);
  const std::size_t n = detail::npy_element_count(src, h.shape, item);
  const std::size_t have = data.size() - start - header_len;
  if (have != n * item) {
    src.fail(std::string(have < n * item ? "truncated: " : "size mismatch: ") + "shape "
             + detail::npy_shape_text(h.shape) + " of " + to_string(h.dtype) + " needs "
             + std::to_string(n * item) + " data bytes but the file holds " + std::to_string(have));
  }
  npy_array out{h.dtype, h.shape, std::vector<std::byte>(have)};
  if (have != 0) std::memcpy(out.bytes.data(), data.data() + start + header_len, have);
  return out;
}

/// An NPY file's shape and values as T (see the typed read_npy).
template <npy_scalar T>
struct npy_data {
  std::vector<std::size_t> shape;
  std::vector<T> values;
};

/// Reads an NPY file whose dtype is T's; `read_npy<float>` also reads float16 files (widened
/// exactly). Throws `disc::error` as read_npy does, and for any other dtype.
template <npy_scalar T>
npy_data<T> read_npy(const std::filesystem::path& file) {
  npy_array a = read_npy(file);
  npy_data<T> out{std::move(a.shape), {}};
  if constexpr (std::same_as<T, float>) {
    if (a.dtype == npy_dtype::float16) {
      const std::size_t n = a.bytes.size() / 2;
      out.values.resize(n);
      for (std::size_t i = 0; i < n; ++i) {
        half h;
        std::memcpy(&h, a.bytes.data() + 2 * i, 2);
        out.values[i] = to_float(h);
      }
      return out;
    }
  }
  if (a.dtype != npy_dtype_of<T>()) {
    throw error("disc::io::read_npy", file.string() + ": holds " + to_string(a.dtype) + " but "
                                          + to_string(npy_dtype_of<T>()) + " was requested");
  }
  out.values.resize(a.bytes.size() / sizeof(T));
  if (!a.bytes.empty()) std::memcpy(out.values.data(), a.bytes.data(), a.bytes.size());
  return out;
}

/// Writes `array` as an NPY file (version 1.0, or 2.0 for a header over 64 KiB), through
/// `path.tmp` renamed over `path`. Throws `disc::error` ("disc::io::write_npy: ...") when the
/// bytes do not match the shape and dtype, or for a failed open, write or rename.
inline void write_npy(const std::filesystem::path& path, const npy_array& array) {
  constexpr const char* where = "disc::io::write_npy";
  const std::size_t expected = array.size() * npy_itemsize(array.dtype);
  require(array.bytes.size() == expected, where,
          path.string() + ": " + std::to_string(array.bytes.size()) + " bytes for shape "
              + detail::npy_shape_text(array.shape) + " of " + to_string(array.dtype) + " ("
              + std::to_string(expected) + " expected)");
  detail::write_atomically(path, where, [&](std::ofstream& out) {
    const std::string pre = detail::npy_preamble(array.dtype, array.shape);
    out.write(pre.data(), static_cast<std::streamsize>(pre.size()));
    out.write(reinterpret_cast<const char*>(array.bytes.data()),
              static_cast<std::streamsize>(array.bytes.size()));
  });
}

/// Writes `values` with `shape` (whose product must be values.size()) as an NPY file.
template <npy_scalar T>
void write_npy(const std::filesystem::path& path, std::span<const T> values,
               std::vector<std::size_t> shape) {
  npy_array a{npy_dtype_of<T>(), std::move(shape), {}};
  require(a.size() == values.size(), "disc::io::write_npy",
          path.string() + ": " + std::to_string(values.size()) + " values for shape "
              + detail::npy_shape_text(a.shape) + " of " + std::to_string(a.size()) + " elements");
  a.bytes.resize(values.size_bytes());
  if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), values.size_bytes());
  write_npy(path, a);
}

}  // namespace disc::io

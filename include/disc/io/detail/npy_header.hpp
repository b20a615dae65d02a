// Internals of the NPY reader and writer: the dtype table, the header dictionary's parser and
// its writer.
#pragma once

#include <disc/io/detail/text.hpp>

#include <cctype>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

namespace disc::io {

/// The element types disc reads and writes in NPY files (all little-endian).
enum class npy_dtype { float32, float16, int32, uint8 };

/// The NPY type string ("<f4", "<f2", "<i4", "|u1") and element size of a dtype.
constexpr const char* npy_descr(npy_dtype t) {
  switch (t) {
    case npy_dtype::float32:
      return "<f4";
    case npy_dtype::float16:
      return "<f2";
    case npy_dtype::int32:
      return "<i4";
    case npy_dtype::uint8:
      return "|u1";
  }
  return "";
}
constexpr std::size_t npy_itemsize(npy_dtype t) {
  switch (t) {
    case npy_dtype::float32:
      return 4;
    case npy_dtype::float16:
      return 2;
    case npy_dtype::int32:
      return 4;
    case npy_dtype::uint8:
      return 1;
  }
  return 0;
}

namespace detail {

/// The parsed header dictionary of an NPY file.
struct npy_header {
  npy_dtype dtype = npy_dtype::float32;
  std::vector<std::size_t> shape;
};

/// A cursor over the header's dictionary text; every failure names the file.
class npy_dict_parser {
 public:
  npy_dict_parser(const source& src, std::string_view text) : src_(src), text_(text) {}

  npy_header parse() {
    bool have_descr = false, have_order = false, have_shape = false;
    npy_header h;
    expect('{');
    while (true) {
      skip_blanks();
      if (peek() == '}') break;
      const std::string key = quoted();
      expect(':');
      if (key == "descr") {
        h.dtype = dtype_of(quoted());
        have_descr = true;
      } else if (key == "fortran_order") {
        const std::string_view order = word();
        if (order == "True") src_.fail("fortran_order is True: only C-order arrays are read");
        if (order != "False") bad("fortran_order must be True or False");
        have_order = true;
      } else if (key == "shape") {
        h.shape = shape();
        have_shape = true;
      } else {
        src_.fail("header has an unknown key '" + key + "'");
      }
      skip_blanks();
      if (peek() == ',') ++pos_;
    }
    if (!have_descr || !have_order || !have_shape) {
      src_.fail("header lacks one of 'descr', 'fortran_order', 'shape'");
    }
    return h;
  }

 private:
  [[noreturn]] void bad(std::string_view what) const {
    src_.fail("malformed header (" + std::string(what) + "): " + std::string(text_));
  }
  void skip_blanks() {
    while (pos_ < text_.size() && (is_separator(text_[pos_]) || text_[pos_] == '\n'))
      ++pos_;
  }
  char peek() {
    skip_blanks();
    if (pos_ >= text_.size()) bad("unexpected end");
    return text_[pos_];
  }
  void expect(char c) {
    if (peek() != c) bad(std::string("expected '") + c + "'");
    ++pos_;
  }
  std::string quoted() {
    const char q = peek();
    if (q != '\'' && q != '"') bad("expected a quoted string");
    const std::size_t end = text_.find(q, pos_ + 1);
    if (end == std::string_view::npos) bad("unterminated string");
    std::string s(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return s;
  }
  std::string_view word() {
    skip_blanks();
    const std::size_t start = pos_;
    while (pos_ < text_.size() && (std::isalnum(static_cast<unsigned char>(text_[pos_])) != 0))
      ++pos_;
    return text_.substr(start, pos_ - start);
  }
  std::vector<std::size_t> shape() {
    std::vector<std::size_t> dims;
    expect('(');
    while (peek() != ')') {
      const std::string_view w = word();
      std::size_t d = 0;
      if (w.empty() || !parse_number(w, d)) bad("shape entries must be non-negative integers");
      dims.push_back(d);
      if (peek() == ',') ++pos_;
    }
    ++pos_;
    return dims;
  }
  npy_dtype dtype_of(const std::string& d) const {
    if (d.size() < 2) src_.fail("unsupported dtype '" + d + "'");
    const char order = d[0];
    const std::string type = d.substr(1);
    if (order != '<' && order != '>' && order != '|' && order != '=') {
      src_.fail("unsupported dtype '" + d + "'");
    }
    if (type == "u1") return npy_dtype::uint8;
    const bool known = type == "f4" || type == "f2" || type == "i4";
    if (!known) {
      src_.fail("unsupported dtype '" + d + "' (float32 <f4, float16 <f2, int32 <i4, uint8 |u1)");
    }
    if (order == '>') src_.fail("dtype '" + d + "' is big-endian: only little-endian is read");
    if (type == "f4") return npy_dtype::float32;
    if (type == "f2") return npy_dtype::float16;
    return npy_dtype::int32;
  }

  const source& src_;
  std::string_view text_;
  std::size_t pos_ = 0;
};

/// The number of elements of `shape` (1 for rank 0); fails when the byte count overflows.
inline std::size_t npy_element_count(const source& src, const std::vector<std::size_t>& shape,
                                     std::size_t itemsize) {
  std::size_t n = 1;
  for (std::size_t d : shape) {
    if (d != 0 && n > std::numeric_limits<std::size_t>::max() / itemsize / d) {
      src.fail("shape is too large");
    }
    n *= d;
  }
  return n;
}

/// "(2, 3)", "(5,)" or "()", as Python writes a tuple.
inline std::string npy_shape_text(const std::vector<std::size_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i != 0) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

/// The magic, version, length and dictionary of an NPY file, padded so that the data starts at
/// a multiple of 64 bytes (version 1.0 unless the dictionary needs more than 65535 bytes).
inline std::string npy_preamble(npy_dtype dtype, const std::vector<std::size_t>& shape) {
  std::string dict = std::string("{'descr': '") + npy_descr(dtype)
                     + "', 'fortran_order': False, 'shape': " + npy_shape_text(shape) + ", }";
  const bool v2 = dict.size() + 1 + 10 > 65535;
  const std::size_t fixed = v2 ? 12 : 10;
  const std::size_t total = (fixed + dict.size() + 1 + 63) / 64 * 64;
  dict.append(total - fixed - dict.size() - 1, ' ');
  dict += '\n';
  std::string out = "\x93NUMPY";
  out += static_cast<char>(v2 ? 2 : 1);
  out += '\0';
  const std::size_t len = dict.size();
  for (std::size_t b = 0; b < (v2 ? 4u : 2u); ++b)
    out += static_cast<char>((len >> (8 * b)) & 0xFFu);
  return out + dict;
}

}  // namespace detail
}  // namespace disc::io

// Internals of disc's readers: whole-file reads, line and token splitting, number parsing and the
// errors that name the file.
#pragma once

#include <disc/core/error.hpp>

#include <charconv>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>

namespace disc::io::detail {

/// One read in progress: the public call and the file, so every error names both.
struct source {
  std::string_view where;
  std::filesystem::path file;

  /// Throws `disc::error(where, "<file>: <what>")`.
  [[noreturn]] void fail(std::string_view what) const {
    throw error(where, file.string() + ": " + std::string(what));
  }
  /// As fail, prefixed with "line N: ".
  [[noreturn]] void fail_line(std::size_t line, std::string_view what) const {
    fail("line " + std::to_string(line) + ": " + std::string(what));
  }
};

/// The whole content of `src.file`; fails for a missing file, a directory or a read error.
inline std::string read_file(const source& src) {
  std::error_code ec;
  if (!std::filesystem::exists(src.file, ec)) src.fail("no such file");
  if (std::filesystem::is_directory(src.file, ec)) src.fail("is a directory, not a file");
  std::ifstream in(src.file, std::ios::binary | std::ios::ate);
  if (!in) src.fail("cannot be opened for reading");
  const std::streamoff size = in.tellg();
  if (size < 0) src.fail("cannot determine the file size");
  std::string data(static_cast<std::size_t>(size), '\0');
  in.seekg(0);
  if (!in.read(data.data(), size)) src.fail("read error");
  return data;
}

/// The next line of `text` from `pos` without its "\n" or "\r\n"; advances `pos` past the line
/// end. False at the end of the text.
inline bool next_line(std::string_view text, std::size_t& pos, std::string_view& line) {
  if (pos >= text.size()) return false;
  std::size_t end = text.find('\n', pos);
  const std::size_t next = end == std::string_view::npos ? text.size() : end + 1;
  if (end == std::string_view::npos) end = text.size();
  line = text.substr(pos, end - pos);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos = next;
  return true;
}

/// True for the characters that separate tokens: blanks, tabs, '\r', '\v', '\f', and ',' when
/// `comma` is set (text point files are often comma-separated).
constexpr bool is_separator(char c, bool comma = false) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f' || (comma && c == ',');
}

/// The next token of `line` from `pos` (empty at the end); advances `pos` past it.
inline std::string_view next_token(std::string_view line, std::size_t& pos, bool comma = false) {
  while (pos < line.size() && is_separator(line[pos], comma))
    ++pos;
  const std::size_t start = pos;
  while (pos < line.size() && !is_separator(line[pos], comma))
    ++pos;
  return line.substr(start, pos - start);
}

/// Parses all of `token` as a number of type T (decimal, exponent, "nan", "inf" and a leading
/// '+' accepted); false if it is not one or does not fit T.
template <class T>
bool parse_number(std::string_view token, T& out) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, out);
  return ec == std::errc() && ptr == end && !token.empty();
}

/// "'token' is not a number", with long tokens shortened.
inline std::string not_a_number(std::string_view token) {
  constexpr std::size_t longest = 32;
  std::string shown(token.substr(0, longest));
  if (token.size() > longest) shown += "...";
  return "'" + shown + "' is not a number";
}

}  // namespace disc::io::detail

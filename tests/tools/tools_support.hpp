// Helpers of the command-line tool tests: temp folders, running a tool and capturing its
// output and exit status, a small JSON reader for the reports, and small input files.
#pragma once

#include "../support/test_support.hpp"

#include <disc/io/npy.hpp>
#include <disc/io/point_cloud.hpp>

#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace tools_test {

namespace fs = std::filesystem;

/// A fresh temp folder, removed at scope exit.
struct temp_dir : disc_test::temp_dir {
  temp_dir() : disc_test::temp_dir("disc_tools_") {}
};

inline std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// A finished tool run.
struct run_result {
  int status = -1;
  std::string out, err;
};

/// Runs `exe` with `args` (each single-quoted for the shell) in `dir`'s files.
inline run_result run_tool(const std::string& exe, const std::vector<std::string>& args,
                           const temp_dir& dir) {
  std::string cmd = "'" + exe + "'";
  for (const auto& a : args)
    cmd += " '" + a + "'";
  const std::string out = dir / "stdout.txt", err = dir / "stderr.txt";
  cmd += " >'" + out + "' 2>'" + err + "'";
  const int raw = std::system(cmd.c_str());
  run_result r{WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, slurp(out), slurp(err)};
  INFO("command: " << cmd << "\nstdout:\n" << r.out << "\nstderr:\n" << r.err);
  return r;
}

/// A parsed JSON value (enough for the tools' reports).
struct json {
  enum class kind { null, boolean, number, string, array, object } type = kind::null;
  double number = 0;
  bool boolean = false;
  std::string text;
  std::vector<json> items;
  std::vector<std::pair<std::string, json>> members;

  const json& operator[](std::string_view key) const {
    for (const auto& [k, v] : members)
      if (k == key) return v;
    FAIL("no key '" << key << "'");
    return *this;
  }
  const json& operator[](std::size_t i) const {
    REQUIRE(i < items.size());
    return items[i];
  }
  [[nodiscard]] bool is_null() const { return type == kind::null; }
  [[nodiscard]] double num() const {
    REQUIRE(type == kind::number);
    return number;
  }
};

class json_parser {
 public:
  explicit json_parser(std::string_view s) : s_(s) {}
  json parse_document() {
    json v = parse();
    skip();
    REQUIRE(p_ == s_.size());
    return v;
  }

 private:
  void skip() {
    while (p_ < s_.size() && (s_[p_] == ' ' || s_[p_] == '\n' || s_[p_] == '\t' || s_[p_] == '\r'))
      ++p_;
  }
  bool eat(char c) {
    skip();
    if (p_ < s_.size() && s_[p_] == c) return ++p_, true;
    return false;
  }
  std::string string_token() {
    REQUIRE(eat('"'));
    std::string out;
    while (p_ < s_.size() && s_[p_] != '"') {
      if (s_[p_] == '\\') ++p_;
      out += s_[p_++];
    }
    REQUIRE(eat('"'));
    return out;
  }
  json parse() {
    skip();
    REQUIRE(p_ < s_.size());
    json v;
    const char c = s_[p_];
    if (c == '{') {
      v.type = json::kind::object;
      ++p_;
      if (eat('}')) return v;
      do {
        std::string k = string_token();
        REQUIRE(eat(':'));
        v.members.emplace_back(std::move(k), parse());
      } while (eat(','));
      REQUIRE(eat('}'));
    } else if (c == '[') {
      v.type = json::kind::array;
      ++p_;
      if (eat(']')) return v;
      do
        v.items.push_back(parse());
      while (eat(','));
      REQUIRE(eat(']'));
    } else if (c == '"') {
      v.type = json::kind::string;
      v.text = string_token();
    } else if (s_.substr(p_, 4) == "null") {
      p_ += 4;
    } else if (s_.substr(p_, 4) == "true" || s_.substr(p_, 5) == "false") {
      v.type = json::kind::boolean;
      v.boolean = s_[p_] == 't';
      p_ += v.boolean ? 4 : 5;
    } else {
      v.type = json::kind::number;
      const std::string rest(s_.substr(p_));
      char* end = nullptr;
      v.number = std::strtod(rest.c_str(), &end);
      REQUIRE(end != rest.c_str());
      p_ += static_cast<std::size_t>(end - rest.c_str());
    }
    return v;
  }
  std::string_view s_;
  std::size_t p_ = 0;
};

inline json parse_json(std::string_view s) {
  return json_parser(s).parse_document();
}

/// A binary PLY of points with int columns.
inline void write_cloud(
    const std::string& file, const std::vector<disc::vec3f>& points,
    const std::vector<std::pair<std::string, std::vector<std::int32_t>>>& cols) {
  std::vector<disc::io::ply_column> c;
  for (const auto& [name, v] : cols)
    c.emplace_back(name, std::span<const std::int32_t>(v));
  disc::io::write_ply(file, points, c);
}

inline void write_rows(const std::string& file, const std::vector<float>& v, std::size_t rows) {
  disc::io::write_npy<float>(file, std::span<const float>(v), {rows, v.size() / rows});
}

inline void write_text(const std::string& file, const std::string& text) {
  std::ofstream(file, std::ios::binary) << text;
}

}  // namespace tools_test

// Command-line plumbing shared by the example programs: number parsing, usage errors, timing and
// the exit-status convention (0 done, 1 disc::error or other failure, 2 bad usage; a tool whose
// disc::errors all come from its inputs, like disc_eval, reports them with 2 too).
#pragma once

#include <disc/core/error.hpp>

#include <charconv>
#include <chrono>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

namespace disc_examples {

/// A bad command line: main prints it with the usage and exits 2.
struct usage_error {
  std::string what;
};

/// Parses all of `text` as a T, or throws usage_error naming `flag`.
template <class T>
T parse(std::string_view text, std::string_view flag) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) {
    throw usage_error{std::string(flag) + ": '" + std::string(text) + "' is not a valid number"};
  }
  return value;
}

/// Comma-separated numbers (floats unless T says otherwise) for `flag`.
template <class T = float>
std::vector<T> parse_list(std::string_view text, std::string_view flag) {
  std::vector<T> values;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    values.push_back(parse<T>(text.substr(start, comma - start), flag));
    if (comma == std::string_view::npos) return values;
    start = comma + 1;
  }
}

/// The value after flag argv[i] (advancing i), or a usage_error.
inline std::string_view flag_value(int argc, char** argv, int& i) {
  if (i + 1 >= argc) throw usage_error{std::string(argv[i]) + " needs a value"};
  return argv[++i];
}

/// Handles an argument no flag claimed: the single INPUT, or a usage_error.
inline void take_input(std::string_view arg, std::string& input) {
  if (arg.starts_with("--")) throw usage_error{"unknown option " + std::string(arg)};
  if (!input.empty()) throw usage_error{"more than one INPUT"};
  input = arg;
}

/// Checks what every example requires: an INPUT and a known backend.
inline void require_input_and_backend(const std::string& input, const std::string& backend) {
  if (input.empty()) throw usage_error{"no INPUT"};
  if (backend != "host" && backend != "cuda") throw usage_error{"--backend is host or cuda"};
}

/// True (after printing `usage` to stdout) when an argument is --help or -h.
inline bool help_requested(int argc, char** argv, const char* usage) {
  for (int i = 1; i < argc; ++i)
    if (std::string_view(argv[i]) == "--help" || std::string_view(argv[i]) == "-h") {
      std::printf("%s", usage);
      return true;
    }
  return false;
}

inline double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

/// Runs `body()` and maps its outcome to the exit status, printing errors to stderr: usage
/// errors 2, disc::error `disc_error_status`, anything else 1.
template <class F>
int run_main(const char* program, const char* usage, F&& body, int disc_error_status = 1) {
  try {
    return body();
  } catch (const usage_error& e) {
    std::cerr << program << ": " << e.what << "\n" << usage;
    return 2;
  } catch (const disc::error& e) {
    std::cerr << e.what() << "\n";  // it names the call (or tool) and the file
    return disc_error_status;
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 1;
  }
}

}  // namespace disc_examples

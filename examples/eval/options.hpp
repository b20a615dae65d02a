// disc_eval's command line.
#pragma once

#include "common/cli.hpp"

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace disc_eval {

constexpr const char* usage =
    "usage: disc_eval semseg (--pred PRED.ply | --map MAP --text-features TF.npy) --gt GT.ply\n"
    "                 --classes CLASSES.txt [--protocol conceptgraphs|hovsg] [--exclude a,b,...]\n"
    "                 [--reconstruction REC.ply] [--json FILE]\n"
    "       disc_eval retrieval (--pred PRED.ply --pred-features PF.npy | --map MAP) --gt GT.ply\n"
    "                 --text-features TF.npy --classes CLASSES.txt [--radius 0.02]\n"
    "                 [--k 5,10,25,100,250,500] [--json FILE]\n"
    "Point clouds carry int properties: `label` (a class index into CLASSES.txt, one name a\n"
    "line; -1 = unlabelled) and, for retrieval, `instance` (-1 = none). PF.npy row i is predicted\n"
    "instance i's feature, TF.npy row c class c's text feature. MAP is a disc::save_map file.\n"
    "--exclude replaces the protocol's default exclusion list (\"\" excludes nothing).\n"
    "Prints a JSON report (also written to --json FILE). Exit status: 0 done, 2 bad usage or\n"
    "bad input (the message names the file or flag), 1 other failures. docs/tools.md.\n";

struct options {
  std::string command;  ///< semseg or retrieval
  std::string pred, pred_features, map, gt, classes, text_features, reconstruction, json;
  std::string protocol;                             ///< empty: conceptgraphs (semseg only)
  std::optional<std::vector<std::string>> exclude;  ///< unset: the protocol's default list
  double radius = 0.02;
  std::vector<std::size_t> ks = {5, 10, 25, 100, 250, 500};
};

/// Comma-separated names ("" is none).
inline std::vector<std::string> split_names(std::string_view text) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  for (std::size_t start = 0;;) {
    const std::size_t comma = text.find(',', start);
    out.emplace_back(text.substr(start, comma - start));
    if (comma == std::string_view::npos) return out;
    start = comma + 1;
  }
}

/// The flags that take a path or a name, and where each goes.
inline constexpr std::string_view text_flags[] = {"--pred", "--pred-features",  "--map",
                                                  "--gt",   "--classes",        "--text-features",
                                                  "--json", "--reconstruction", "--protocol"};

inline bool known_flag(std::string_view arg) {
  for (std::string_view f : text_flags)
    if (arg == f) return true;
  return arg == "--exclude" || arg == "--radius" || arg == "--k";
}

/// Stores one (known) flag's value in `o`.
inline void take_flag(options& o, std::string_view arg, std::string_view value) {
  using disc_examples::parse;
  using disc_examples::parse_list;
  std::string* const paths[] = {&o.pred, &o.pred_features,  &o.map,
                                &o.gt,   &o.classes,        &o.text_features,
                                &o.json, &o.reconstruction, &o.protocol};
  for (std::size_t i = 0; i < std::size(text_flags); ++i)
    if (arg == text_flags[i]) *paths[i] = value;
  if (arg == "--exclude") o.exclude = split_names(value);
  if (arg == "--radius") o.radius = parse<double>(value, arg);
  if (arg == "--k") o.ks = parse_list<std::size_t>(value, arg);
}

/// Which flags a command needs and which it does not take.
inline void check_flags(const options& o) {
  using disc_examples::usage_error;
  const auto need = [](const std::string& v, const char* flag) {
    if (v.empty()) throw usage_error{std::string(flag) + " is required"};
  };
  const auto refuse = [&](const std::string& v, const char* flag) {
    if (!v.empty()) throw usage_error{std::string(flag) + " is not a flag of " + o.command};
  };
  need(o.gt, "--gt");
  need(o.classes, "--classes");
  if (o.map.empty() == o.pred.empty()) throw usage_error{"give exactly one of --pred and --map"};
  if (o.command == "semseg") {
    if (!o.map.empty()) need(o.text_features, "--text-features (with --map)");
    refuse(o.pred_features, "--pred-features");
    if (!o.protocol.empty() && o.protocol != "conceptgraphs" && o.protocol != "hovsg")
      throw usage_error{"--protocol is conceptgraphs or hovsg, not '" + o.protocol + "'"};
    return;
  }
  need(o.text_features, "--text-features");
  if (!o.pred.empty()) need(o.pred_features, "--pred-features (with --pred)");
  if (!o.map.empty()) refuse(o.pred_features, "--pred-features (with --map)");
  refuse(o.reconstruction, "--reconstruction");
  refuse(o.protocol, "--protocol");
  if (o.exclude) throw usage_error{"--exclude is not a flag of retrieval"};
  if (!(o.radius >= 0) || o.radius > 1e6) throw usage_error{"--radius must be in [0, 1e6]"};
  for (std::size_t k : o.ks)
    if (k == 0) throw usage_error{"--k values must be at least 1"};
}

inline options parse_args(int argc, char** argv) {
  using disc_examples::usage_error;
  if (argc < 2) throw usage_error{"no command (semseg or retrieval)"};
  options o;
  o.command = argv[1];
  if (o.command != "semseg" && o.command != "retrieval")
    throw usage_error{"unknown command '" + o.command + "' (semseg or retrieval)"};
  for (int i = 2; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (!arg.starts_with("--")) throw usage_error{"unexpected argument '" + std::string(arg) + "'"};
    if (!known_flag(arg)) throw usage_error{"unknown option " + std::string(arg)};
    take_flag(o, arg, disc_examples::flag_value(argc, argv, i));
  }
  check_flags(o);
  return o;
}

}  // namespace disc_eval

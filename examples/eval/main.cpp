// disc_eval: the paper's evaluation protocols on files (issue 9).
//
//   disc_eval semseg    (--pred PRED.ply | --map MAP --text-features TF.npy) --gt GT.ply
//                       --classes CLASSES.txt [--protocol conceptgraphs|hovsg]
//                       [--exclude a,b,...] [--reconstruction REC.ply] [--json FILE]
//   disc_eval retrieval (--pred PRED.ply --pred-features PF.npy | --map MAP) --gt GT.ply
//                       --text-features TF.npy --classes CLASSES.txt [--radius 0.02]
//                       [--k 5,10,25,100,250,500] [--json FILE]
//
// Prints a JSON report on stdout (and to --json FILE). Exit status: 0 done, 2 bad usage or bad
// input (missing or malformed files, mismatched sizes, classes out of range: disc::error, whose
// message names the file or flag), 1 any other failure. docs/tools.md describes the reports.
#include "common/cli.hpp"
#include "eval/options.hpp"
#include "eval/retrieval.hpp"
#include "eval/semseg.hpp"

#include <disc/io/detail/atomic_write.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <string_view>

namespace disc_eval {

inline int main_body(int argc, char** argv) {
  if (disc_examples::help_requested(argc, argv, usage)) return 0;
  const options o = parse_args(argc, argv);
  const std::string report = o.command == "semseg" ? run_semseg(o) : run_retrieval(o);
  if (!o.json.empty()) {
    disc::io::detail::write_atomically(o.json, "disc_eval --json", [&](std::ofstream& out) {
      out.write(report.data(), static_cast<std::streamsize>(report.size()));
    });
  }
  std::fwrite(report.data(), 1, report.size(), stdout);
  return 0;
}

}  // namespace disc_eval

int main(int argc, char** argv) {
  return disc_examples::run_main(
      "disc_eval", disc_eval::usage, [&] { return disc_eval::main_body(argc, argv); }, 2);
}

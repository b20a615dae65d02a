// disc_dbscan: DBSCAN clusters of a point file.
//
//   disc_dbscan INPUT --eps E --min-points M [--backend host|cuda] [--output OUT.ply]
//
// INPUT is a PLY or text point file (.ply, .xyz, .txt, .pts). Writes the points with an int
// `label` property (-1 = noise) if asked. Prints a summary; the last line is exactly
// "clusters: N noise: K". Exit status: 0 done, 1 disc::error (or other failure), 2 usage.
#include <disc/cluster.hpp>
#include <disc/core.hpp>
#include <disc/io/point_cloud.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli.hpp"

namespace {

using namespace disc_examples;

constexpr const char* usage =
    "usage: disc_dbscan INPUT --eps E --min-points M [--backend host|cuda] [--output OUT.ply]\n"
    "INPUT: .ply, .xyz, .txt or .pts point file\n";

struct options {
  std::string input, output, backend = "host";
  float eps = 0;
  int min_points = 0;
};

options parse_args(int argc, char** argv) {
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--eps")
      o.eps = parse<float>(flag_value(argc, argv, i), arg);
    else if (arg == "--min-points")
      o.min_points = parse<int>(flag_value(argc, argv, i), arg);
    else if (arg == "--backend")
      o.backend = flag_value(argc, argv, i);
    else if (arg == "--output")
      o.output = flag_value(argc, argv, i);
    else
      take_input(arg, o.input);
  }
  require_input_and_backend(o.input, o.backend);
  if (!(o.eps > 0)) throw usage_error{"--eps must be given and positive"};
  if (o.min_points < 1) throw usage_error{"--min-points must be given and at least 1"};
  return o;
}

/// Clusters on `policy`, prints the summary, writes the output if asked; returns the last line.
template <class Policy>
std::string cluster_and_report(const Policy& policy, const options& o,
                               const std::vector<disc::vec3f>& points) {
  const auto start = std::chrono::steady_clock::now();
  auto input = disc::to_buffer(policy, points);
  auto result = disc::dbscan(policy, input, o.eps, o.min_points);
  const std::vector<std::int32_t> labels = disc::to_host(policy, result.labels);
  std::printf("dbscan (%s, eps %g, min points %d): %.2f ms (with the copies)\n", o.backend.c_str(),
              double(o.eps), o.min_points, ms_since(start));
  if (!o.output.empty()) {
    disc::io::write_ply(o.output, points, {{"label", labels}});
    std::printf("wrote %s (points with a label property, -1 = noise)\n", o.output.c_str());
  }
  const auto noise = std::count(labels.begin(), labels.end(), -1);
  return "clusters: " + std::to_string(result.total_clusters) + " noise: " + std::to_string(noise);
}

int run(const options& o) {
  if (o.backend == "cuda" && !DISC_HAS_CUDA) {
    throw disc::error("disc_dbscan", "--backend cuda needs a CUDA build (this one is host-only)");
  }
  const auto start = std::chrono::steady_clock::now();
  const std::vector<disc::vec3f> points = disc::io::read_point_cloud(o.input).points;
  std::printf("read %s: %zu points in %.2f ms\n", o.input.c_str(), points.size(), ms_since(start));
  std::string last;
  if (o.backend == "cuda") {
#if DISC_HAS_CUDA
    last = cluster_and_report(disc::cuda{}, o, points);
#endif
  } else {
    last = cluster_and_report(disc::host{}, o, points);
  }
  std::printf("%s\n", last.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return disc_examples::run_main("disc_dbscan", usage, [&] { return run(parse_args(argc, argv)); });
}

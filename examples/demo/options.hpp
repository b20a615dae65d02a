// disc_demo's command line.
#pragma once

#include "common/cli.hpp"
#include "common/settings.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace disc_demo {

constexpr const char* usage =
    "usage: disc_demo [--floors F] [--rooms R] [--objects K] [--frames N] [--seed S]\n"
    "                 [--noise on|off] [--backend host|cuda|auto] [--output DIR]\n"
    "                 [--width W --height H] [--stride S] [--coverage-stride S]\n"
    "                 [--snapshot FILE.png] [--explain] [--min-voxel-hits N] [--set NAME=VALUE]\n"
    "Maps a synthetic building (F floors of R rooms with about K objects per room) from N frames\n"
    "of its exploration trajectory and scores the map against the ground truth.\n"
    "Defaults: 2 floors, 10 rooms per floor, 25 objects per room, 2000 frames, seed 1, noise on,\n"
    "backend auto (cuda when built with nvcc and a GPU is present), 640 x 480, the mapper\n"
    "back-projecting every pixel (stride 1). The host backend uses --frames 1000 --stride 2\n"
    "unless given (see docs/demo.md). --output DIR writes map.discmap, map.ply (one colour per\n"
    "instance) and frames.csv. --coverage-stride S (default 2): the coverage analysis casts rays\n"
    "through every S-th pixel of every mapped pose. --snapshot FILE.png renders the final map\n"
    "(the ground floor, below 2.2 m, coloured by instance). --explain lists every covered object\n"
    "that no instance matched, and every unmatched object instance, with their best overlaps.\n"
    "--min-voxel-hits N: finalize prunes the voxels of an instance that fewer than N of its\n"
    "observations contained (mapper_config::min_voxel_hits; default the library's).\n"
    "--set NAME=VALUE (repeatable) overrides one mapper_config threshold, e.g. assoc_dino=0.7\n"
    "or dbscan_min_points=20 (examples/common/settings.hpp lists the names).\n";

/// Frames of the default run on the host backend: 2000 frames of the default scene take too
/// long on a small CPU (docs/demo.md has the measurements).
constexpr std::size_t host_default_frames = 1000;
/// Back-projection stride on the host unless given (CUDA: 1, every pixel).
constexpr int host_default_stride = 2;

struct options {
  std::uint32_t floors = 2, rooms = 10, objects = 25;
  std::size_t frames = 2000;
  bool frames_given = false;
  std::uint64_t seed = 1;
  bool noise = true;
  std::string backend = "auto", output;
  int width = 640, height = 480;
  int stride = 0;  ///< 0: the backend's default
  int coverage_stride = 2;
  std::string snapshot;
  bool explain = false;
  int min_voxel_hits = 0;             ///< 0: the library's default
  std::vector<std::string> settings;  ///< --set NAME=VALUE, in order
  bool host_defaults = false;         ///< frames or stride were set to the host's defaults
};

inline options parse_args(int argc, char** argv) {
  using disc_examples::flag_value;
  using disc_examples::parse;
  using disc_examples::usage_error;
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&] {
      return flag_value(argc, argv, i);
    };
    if (arg == "--floors")
      o.floors = parse<std::uint32_t>(value(), arg);
    else if (arg == "--rooms")
      o.rooms = parse<std::uint32_t>(value(), arg);
    else if (arg == "--objects")
      o.objects = parse<std::uint32_t>(value(), arg);
    else if (arg == "--frames")
      o.frames = parse<std::size_t>(value(), arg), o.frames_given = true;
    else if (arg == "--seed")
      o.seed = parse<std::uint64_t>(value(), arg);
    else if (arg == "--width")
      o.width = parse<int>(value(), arg);
    else if (arg == "--height")
      o.height = parse<int>(value(), arg);
    else if (arg == "--stride") {
      o.stride = parse<int>(value(), arg);
      if (o.stride < 1) throw usage_error{"--stride must be in [1, 16]"};
    } else if (arg == "--coverage-stride") {
      o.coverage_stride = parse<int>(value(), arg);
      if (o.coverage_stride < 1 || o.coverage_stride > 64)
        throw usage_error{"--coverage-stride must be in [1, 64]"};
    } else if (arg == "--snapshot")
      o.snapshot = value();
    else if (arg == "--explain")
      o.explain = true;
    else if (arg == "--min-voxel-hits") {
      o.min_voxel_hits = parse<int>(value(), arg);
      if (o.min_voxel_hits < 1 || o.min_voxel_hits > 65535)
        throw usage_error{"--min-voxel-hits must be in [1, 65535]"};
    } else if (arg == "--set")
      o.settings.emplace_back(value());
    else if (arg == "--output")
      o.output = value();
    else if (arg == "--backend")
      o.backend = value();
    else if (arg == "--noise") {
      const std::string_view v = value();
      if (v != "on" && v != "off") throw usage_error{"--noise is on or off"};
      o.noise = v == "on";
    } else
      throw usage_error{"unknown argument " + std::string(arg)};
  }
  if (o.backend != "host" && o.backend != "cuda" && o.backend != "auto")
    throw usage_error{"--backend is host, cuda or auto"};
  if (o.stride < 0 || o.stride > 16) throw usage_error{"--stride must be in [1, 16]"};
  if (o.frames == 0) throw usage_error{"--frames must be at least 1"};
  disc::mapper_config scratch;  // a bad --set fails here, before any work
  for (const auto& s : o.settings)
    disc_examples::apply_setting(scratch, s);
  disc::validate(scratch);
  if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
    throw usage_error{"--width and --height must be in [16, 8192]"};
  return o;
}

}  // namespace disc_demo

// disc_replay's command line.
#pragma once

#include "common/cli.hpp"

#include <cstddef>
#include <string>
#include <string_view>

namespace disc_replay {

constexpr const char* usage =
    "usage: disc_replay ROOT --format replica|scannet|tum|7scenes [--inference DIR]\n"
    "                   [--stride N] [--max-frames N] [--backend host|cuda|auto]\n"
    "                   [--pixel-stride S] [--no-finalize] [--output MAP]\n"
    "Maps the RGB-D sequence at ROOT with disc::mapper. DIR holds the caller's model outputs per\n"
    "frame (the layout of disc/io/datasets/inference.hpp: masks.png, confidences.npy, dino.npy,\n"
    "clip.npy, clip_global.npy in DIR/frame_%06d, by the dataset's frame number); without it\n"
    "the masks come from the geometric segmenter (disc::depth_segments) and the features are\n"
    "constant, so only geometry decides. --stride N maps every N-th frame (default 1),\n"
    "--max-frames N at most N of them; --pixel-stride S back-projects every S-th pixel (default\n"
    "2 on the host, 1 on CUDA). The map is finalized unless --no-finalize; --output saves it\n"
    "(disc::save_map). Per-frame statistics go to stdout, the progress bar to stderr; the last\n"
    "line is \"summary: frames=... instances=... voxels=... ms_per_frame=... backend=...\".\n"
    "Exit status: 0 done, 1 disc::error (bad data: the message names the file) or other\n"
    "failure, 2 bad usage. docs/tools.md.\n";

/// Back-projection stride on the host unless given (CUDA: 1), as in disc_demo.
constexpr int host_default_pixel_stride = 2;

struct options {
  std::string root, format, inference, output, backend = "host";
  std::size_t stride = 1, max_frames = 0;  ///< max_frames 0: all
  int pixel_stride = 0;                    ///< 0: the backend's default
  bool finalize = true;
};

inline options parse_args(int argc, char** argv) {
  using disc_examples::flag_value;
  using disc_examples::parse;
  using disc_examples::usage_error;
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    if (arg == "--format")
      o.format = flag_value(argc, argv, i);
    else if (arg == "--inference")
      o.inference = flag_value(argc, argv, i);
    else if (arg == "--stride")
      o.stride = parse<std::size_t>(flag_value(argc, argv, i), arg);
    else if (arg == "--max-frames")
      o.max_frames = parse<std::size_t>(flag_value(argc, argv, i), arg);
    else if (arg == "--pixel-stride") {
      o.pixel_stride = parse<int>(flag_value(argc, argv, i), arg);
      if (o.pixel_stride < 1) throw usage_error{"--pixel-stride must be in [1, 16]"};
    } else if (arg == "--backend")
      o.backend = flag_value(argc, argv, i);
    else if (arg == "--output")
      o.output = flag_value(argc, argv, i);
    else if (arg == "--no-finalize")
      o.finalize = false;
    else
      disc_examples::take_input(arg, o.root);
  }
  if (o.root.empty()) throw usage_error{"no ROOT"};
  if (o.format.empty()) throw usage_error{"--format is required (replica, scannet, tum, 7scenes)"};
  if (o.backend != "host" && o.backend != "cuda" && o.backend != "auto")
    throw usage_error{"--backend is host, cuda or auto"};
  if (o.stride == 0) throw usage_error{"--stride must be at least 1"};
  if (o.pixel_stride > 16) throw usage_error{"--pixel-stride must be in [1, 16]"};
  return o;
}

}  // namespace disc_replay

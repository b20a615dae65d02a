// disc_large_scene's command line.
#pragma once

#include "common/cli.hpp"
#include "common/settings.hpp"

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace disc_large_scene {

constexpr const char* usage =
    "usage: disc_large_scene [--backend host|cuda] [--frames N] [--floors F] [--rooms R]\n"
    "                        [--objects K] [--seed S] [--stride S] [--noise on|off]\n"
    "                        [--pose-step K] [--sample-every N] [--width W --height H]\n"
    "                        [--coverage-stride S] [--csv FILE] [--set NAME=VALUE]...\n"
    "                        [--profile-frames A:B]\n"
    "Maps N frames of a synthetic building's exploration trajectory with disc::mapper and\n"
    "records, per frame, the integrate time (simulation excluded), the instance and voxel counts\n"
    "and (every --sample-every frames) host RSS and device memory in use, to --csv FILE.\n"
    "Defaults: cuda when built with nvcc, 4000 frames, 3 floors x 14 rooms x 50 objects, seed 1,\n"
    "stride 1, noise on, pose step 1 (consecutive poses; the path runs back and forth when N is\n"
    "larger than it), memory every frame, 640 x 480, no coverage analysis (--coverage-stride S:\n"
    "ray-cast coverage of every mapped pose at every S-th pixel after the run; the summary\n"
    "prints coverage=-1 without it). --set overrides one disc::mapper_config setting, as in\n"
    "disc_demo (e.g. --set time_stages=0: no per-stage clock, whose laps wait for the device).\n"
    "--profile-frames A:B brackets the integrates of frames [A, B) with cudaProfilerStart/Stop, "
    "for\n"
    "ncu --profile-from-start off (CUDA builds; ignored on the host).\n";

struct options {
  std::string backend = DISC_HAS_CUDA ? "cuda" : "host", csv;
  std::size_t frames = 4000, pose_step = 1, sample_every = 1;
  std::size_t profile_from = 0, profile_to = 0;  ///< --profile-frames A:B; empty when equal
  std::uint32_t floors = 3, rooms = 14, objects = 50;
  std::uint64_t seed = 1;
  int stride = 1, width = 640, height = 480, coverage_stride = 0;
  bool noise = true;
  std::vector<std::string> settings;  ///< --set NAME=VALUE, in order
};

inline bool parse_on_off(std::string_view v, std::string_view flag) {
  if (v != "on" && v != "off")
    throw disc_examples::usage_error{std::string(flag) + " is on or off"};
  return v == "on";
}

inline void parse_range(std::string_view v, std::string_view flag, std::size_t& from,
                        std::size_t& to) {
  const auto colon = v.find(':');
  if (colon == std::string_view::npos)
    throw disc_examples::usage_error{std::string(flag) + " is A:B"};
  from = disc_examples::parse<std::size_t>(v.substr(0, colon), flag);
  to = disc_examples::parse<std::size_t>(v.substr(colon + 1), flag);
}

inline void check(const options& o) {
  using disc_examples::usage_error;
  if (o.backend != "host" && o.backend != "cuda") throw usage_error{"--backend is host or cuda"};
  if (o.frames == 0) throw usage_error{"--frames must be at least 1"};
  if (o.profile_from > o.profile_to || o.profile_to > o.frames)
    throw usage_error{"--profile-frames A:B needs A <= B <= --frames"};
  if (o.pose_step == 0) throw usage_error{"--pose-step must be at least 1"};
  if (o.sample_every == 0) throw usage_error{"--sample-every must be at least 1"};
  if (o.stride < 1 || o.stride > 16) throw usage_error{"--stride must be in [1, 16]"};
  if (o.coverage_stride < 0 || o.coverage_stride > 64)
    throw usage_error{"--coverage-stride must be in [1, 64]"};
  if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
    throw usage_error{"--width and --height must be in [16, 8192]"};
  disc::mapper_config scratch;  // a bad --set fails here, before any work
  for (const auto& s : o.settings)
    disc_examples::apply_setting(scratch, s);
  disc::validate(scratch);
}

inline options parse_args(int argc, char** argv) {
  using disc_examples::flag_value;
  using disc_examples::parse;
  options o;
  for (int i = 1; i < argc; ++i) {
    const std::string_view arg = argv[i];
    const auto value = [&] {
      return flag_value(argc, argv, i);
    };
    if (arg == "--backend")
      o.backend = value();
    else if (arg == "--csv")
      o.csv = value();
    else if (arg == "--frames")
      o.frames = parse<std::size_t>(value(), arg);
    else if (arg == "--pose-step")
      o.pose_step = parse<std::size_t>(value(), arg);
    else if (arg == "--sample-every")
      o.sample_every = parse<std::size_t>(value(), arg);
    else if (arg == "--floors")
      o.floors = parse<std::uint32_t>(value(), arg);
    else if (arg == "--rooms")
      o.rooms = parse<std::uint32_t>(value(), arg);
    else if (arg == "--objects")
      o.objects = parse<std::uint32_t>(value(), arg);
    else if (arg == "--seed")
      o.seed = parse<std::uint64_t>(value(), arg);
    else if (arg == "--stride")
      o.stride = parse<int>(value(), arg);
    else if (arg == "--coverage-stride")
      o.coverage_stride = parse<int>(value(), arg);
    else if (arg == "--width")
      o.width = parse<int>(value(), arg);
    else if (arg == "--height")
      o.height = parse<int>(value(), arg);
    else if (arg == "--noise")
      o.noise = parse_on_off(value(), arg);
    else if (arg == "--profile-frames")
      parse_range(value(), arg, o.profile_from, o.profile_to);
    else if (arg == "--set")
      o.settings.emplace_back(value());
    else
      throw disc_examples::usage_error{"unknown argument " + std::string(arg)};
  }
  check(o);
  return o;
}

}  // namespace disc_large_scene

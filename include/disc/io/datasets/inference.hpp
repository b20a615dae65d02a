// disc::io::read_inference_frame and write_inference_frame: a caller's per-frame model outputs
// (instance masks, their confidences, DINO and CLIP patch grids, the global CLIP embedding) in
// a documented folder layout, so models run in Python once and disc replays them.
//
// Layout, one folder per frame, named by the dataset's frame id (frame_info::id):
//   DIR/frame_%06d/masks.png        16-bit (or 8-bit) single-channel label image, H x W:
//                                   0 = no mask, k > 0 = mask k - 1
//   DIR/frame_%06d/confidences.npy  float32 (or float16) [N], N = the number of masks
//   DIR/frame_%06d/dino.npy         float32 or float16 [h, w, C] DINO patch features
//   DIR/frame_%06d/clip.npy         float32 or float16 [h, w, C] CLIP patch features
//   DIR/frame_%06d/clip_global.npy  float32 or float16 [C] global CLIP image embedding
#pragma once

#include <disc/features/half.hpp>
#include <disc/features/patch_grid.hpp>
#include <disc/io/datasets/png16.hpp>
#include <disc/io/npy.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>
#include <vector>

namespace disc::io {

/// A dense h x w x C grid of patch features, row-major with the channel fastest, as float.
struct feature_grid {
  std::uint32_t rows = 0;      ///< h
  std::uint32_t cols = 0;      ///< w
  std::uint32_t channels = 0;  ///< C
  std::vector<float> values;   ///< rows * cols * channels

  [[nodiscard]] bool empty() const noexcept { return values.empty(); }
};

/// One frame's model outputs.
struct inference_frame {
  int width = 0;                     ///< W of the mask image
  int height = 0;                    ///< H
  std::vector<std::int32_t> labels;  ///< H * W, row-major; 0 = none, k = mask k - 1
  std::vector<float> confidences;    ///< one per mask
  feature_grid dino;                 ///< empty when not read
  feature_grid clip;                 ///< empty when not read
  std::vector<float> clip_global;    ///< clip.channels values; empty when not read

  [[nodiscard]] std::uint32_t mask_count() const noexcept {
    return static_cast<std::uint32_t>(confidences.size());
  }
  /// The CLIP grid (with clip_global) as a disc::patch_grid over this frame's host memory, for
  /// disc::host{} calls (upload for disc::cuda{}); valid while the frame lives.
  [[nodiscard]] patch_grid<float> clip_grid() const { return grid(clip, clip_global); }
  /// The DINO grid as a disc::patch_grid over host memory (no global embedding).
  [[nodiscard]] patch_grid<float> dino_grid() const { return grid(dino, {}); }

 private:
  patch_grid<float> grid(const feature_grid& g, const std::vector<float>& global) const {
    return {as_view(g.values),
            as_view(global),
            g.rows,
            g.cols,
            g.channels,
            static_cast<std::uint32_t>(height),
            static_cast<std::uint32_t>(width)};
  }
};

/// Which of a frame's feature files read_inference_frame reads (and so requires).
struct inference_parts {
  bool dino = true;  ///< dino.npy
  bool clip = true;  ///< clip.npy and clip_global.npy
};

/// DIR/frame_%06d for frame id `frame_index`.
inline std::filesystem::path inference_frame_dir(const std::filesystem::path& dir,
                                                 std::int64_t frame_index) {
  require(frame_index >= 0 && frame_index <= 999999999, "disc::io::inference_frame_dir",
          "frame index must be in [0, 999999999], got " + std::to_string(frame_index));
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06lld", static_cast<long long>(frame_index));
  return dir / name;
}

namespace detail {

inline constexpr const char* inference_where = "disc::io::read_inference_frame";

/// An [h, w, C] feature file as a grid: positive dimensions that fit uint32, finite values, a
/// grid no finer than the h x w image.
inline feature_grid read_feature_grid(const std::filesystem::path& file, int width, int height) {
  const source src{inference_where, file};
  npy_data<float> a = read_npy<float>(file);  // its errors name the file
  if (a.shape.size() != 3) {
    src.fail("has shape " + npy_shape_text(a.shape) + "; a patch grid is [h, w, C]");
  }
  for (std::size_t d : a.shape)
    if (d == 0 || d > std::numeric_limits<std::uint32_t>::max()) {
      src.fail("has shape " + npy_shape_text(a.shape) + "; every dimension must be positive");
    }
  if (a.shape[0] > static_cast<std::size_t>(height)
      || a.shape[1] > static_cast<std::size_t>(width)) {
    src.fail("grid " + npy_shape_text(a.shape) + " is finer than the " + std::to_string(height)
             + " x " + std::to_string(width) + " mask image");
  }
  for (std::size_t i = 0; i < a.values.size(); ++i)
    if (!std::isfinite(a.values[i])) src.fail("value " + std::to_string(i) + " is not finite");
  return {static_cast<std::uint32_t>(a.shape[0]), static_cast<std::uint32_t>(a.shape[1]),
          static_cast<std::uint32_t>(a.shape[2]), std::move(a.values)};
}

/// A rank-1 float file of finite values.
inline std::vector<float> read_vector(const std::filesystem::path& file) {
  const source src{inference_where, file};
  npy_data<float> a = read_npy<float>(file);  // its errors name the file
  if (a.shape.size() != 1) src.fail("has shape " + npy_shape_text(a.shape) + "; expected [N]");
  for (std::size_t i = 0; i < a.values.size(); ++i)
    if (!std::isfinite(a.values[i])) src.fail("value " + std::to_string(i) + " is not finite");
  return std::move(a.values);
}

}  // namespace detail

/// Reads frame `frame_index`'s outputs from `dir` (layout in the file comment). Throws
/// disc::error ("disc::io::read_inference_frame: <file>: ...") naming the file for a missing or
/// undecodable file, a multi-channel mask image, a confidence file that is not [N], a label
/// above N (naming its pixel), a grid that is not [h, w, C] or is finer than the mask image, a
/// clip_global whose size is not clip's C, and any non-finite value.
inline inference_frame read_inference_frame(const std::filesystem::path& dir,
                                            std::int64_t frame_index, inference_parts parts = {}) {
  const std::filesystem::path d = inference_frame_dir(dir, frame_index);
  inference_frame f;
  const gray16_image masks = read_png16(d / "masks.png", true, detail::inference_where);
  f.width = masks.width;
  f.height = masks.height;
  f.confidences = detail::read_vector(d / "confidences.npy");
  f.labels.assign(masks.values.begin(), masks.values.end());
  for (std::size_t i = 0; i < f.labels.size(); ++i) {
    if (static_cast<std::size_t>(f.labels[i]) > f.confidences.size()) {
      detail::source{detail::inference_where, d / "masks.png"}.fail(
          "label " + std::to_string(f.labels[i]) + " at pixel (" + std::to_string(i % masks.width)
          + ", " + std::to_string(i / masks.width) + ") but confidences.npy holds "
          + std::to_string(f.confidences.size()) + " masks");
    }
  }
  if (parts.dino) f.dino = detail::read_feature_grid(d / "dino.npy", f.width, f.height);
  if (parts.clip) {
    f.clip = detail::read_feature_grid(d / "clip.npy", f.width, f.height);
    f.clip_global = detail::read_vector(d / "clip_global.npy");
    if (f.clip_global.size() != f.clip.channels) {
      detail::source{detail::inference_where, d / "clip_global.npy"}.fail(
          "holds " + std::to_string(f.clip_global.size()) + " values but clip.npy has "
          + std::to_string(f.clip.channels) + " channels");
    }
  }
  return f;
}

namespace detail {

template <feature_scalar T>
void write_floats(const std::filesystem::path& path, const std::vector<float>& v,
                  std::vector<std::size_t> shape) {
  if constexpr (std::same_as<T, float>) {
    write_npy<float>(path, std::span<const float>(v), std::move(shape));
  } else {
    std::vector<T> h(v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      h[i] = from_float<T>(v[i]);
    write_npy<T>(path, std::span<const T>(h), std::move(shape));
  }
}

}  // namespace detail

/// Writes `f` into DIR/frame_%06d (created as needed) in the layout read_inference_frame reads:
/// masks.png (16-bit), confidences.npy (float32), and, for each non-empty grid, dino.npy,
/// clip.npy and clip_global.npy as float32, or float16 when `half_features`. Throws disc::error
/// ("disc::io::write_inference_frame: ...") for labels outside [0, min(N, 65535)], sizes that do
/// not match, non-finite values, or a failed write.
inline void write_inference_frame(const std::filesystem::path& dir, std::int64_t frame_index,
                                  const inference_frame& f, bool half_features = false) {
  constexpr const char* where = "disc::io::write_inference_frame";
  require(f.width > 0 && f.height > 0
              && f.labels.size()
                     == static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height),
          where, "labels must hold width * height values for a positive size");
  require(f.confidences.size() <= 65535, where, "a 16-bit mask image holds at most 65535 masks");
  std::vector<std::uint16_t> png(f.labels.size());
  for (std::size_t i = 0; i < png.size(); ++i) {
    require(f.labels[i] >= 0 && static_cast<std::size_t>(f.labels[i]) <= f.confidences.size(),
            where,
            "label " + std::to_string(f.labels[i]) + " at index " + std::to_string(i)
                + " is outside [0, " + std::to_string(f.confidences.size()) + "]");
    png[i] = static_cast<std::uint16_t>(f.labels[i]);
  }
  const auto check = [&](const std::vector<float>& v, const char* what) {
    for (float x : v)
      require(std::isfinite(x), where, std::string(what) + " holds a non-finite value");
  };
  check(f.confidences, "confidences");
  const std::filesystem::path d = inference_frame_dir(dir, frame_index);
  std::error_code ec;
  std::filesystem::create_directories(d, ec);
  require(!ec, where, d.string() + ": cannot be created: " + ec.message());
  write_png16(d / "masks.png", f.width, f.height, png);
  write_npy<float>(d / "confidences.npy", std::span<const float>(f.confidences),
                   {f.confidences.size()});
  const auto grid = [&](const feature_grid& g, const char* name) {
    if (g.empty()) return;
    require(g.values.size() == std::size_t{g.rows} * g.cols * g.channels, where,
            std::string(name) + " holds " + std::to_string(g.values.size())
                + " values, not rows * cols * channels");
    check(g.values, name);
    const std::vector<std::size_t> shape{g.rows, g.cols, g.channels};
    half_features ? detail::write_floats<half>(d / name, g.values, shape)
                  : detail::write_floats<float>(d / name, g.values, shape);
  };
  grid(f.dino, "dino.npy");
  grid(f.clip, "clip.npy");
  if (!f.clip_global.empty()) {
    check(f.clip_global, "clip_global");
    half_features
        ? detail::write_floats<half>(d / "clip_global.npy", f.clip_global, {f.clip_global.size()})
        : detail::write_floats<float>(d / "clip_global.npy", f.clip_global, {f.clip_global.size()});
  }
}

}  // namespace disc::io
